// Exact stick-slip clutches (Modelica.Mechanics.Rotational.Components.Clutch and OneWayClutch
// semantics; docs/elements.md "Clutches"): Coulomb friction between two ports pressed
// together by a normal force fn(t) = fn_max e(t), e the engagement (a number, or waveforms of
// time, models/waveform.hpp), disengaged where fn <= 0:
//   sliding:  tau = cgeo mu(|w_rel|) fn, opposing w_rel = w_0 - w_1 (mu a value or a table
//             over the slip speed, interpolated linearly);
//   stuck:    w_rel = 0, the torque whatever the constraint needs, up to the break-away torque
//             peak cgeo mu(0) fn (peak >= 1, the static friction's excess).
// `one_way_clutch` adds a freewheel in parallel: w_rel never becomes negative (port 0 may overrun
// port 1, never lag it; a stator on its one-way clutch is `between: [stator, ground]`), it is
// stuck against any torque that would make it so, and it breaks away forward above the
// clutch's peak torque (1e-4 cgeo mu(0) fn_max while disengaged, as Modelica's).
// The time simulation switches the modes at state events (models/simulation/simulator.hpp);
// AddForces is the sliding law alone (zero torque at w_rel = 0), for evaluations that keep no
// mode. A two-way clutch engaged at t = 0 also emits HeldClutch: the linear analysis and the
// steady state take it stuck (rigid, carrying the mean torque), and the time simulation starts
// it stuck there. The one-way clutch's stuck state depends on the torque's sign, which the
// linear analysis does not decide: Linearize refuses it.
#pragma once

#include "models/element.hpp"
#include "models/element_builder.hpp"
#include "models/waveform.hpp"

namespace ttfit::models {

class Clutch : public Element, public StickSlipLaw {
 public:
  struct Indices {
    ScalarOrTable mu;       // over the slip speed (rad/s)
    int peak = -1, cgeo = -1, fn_max = -1;
  };
  Clutch(std::string name, std::vector<int> ports, Indices idx, double engagement, std::vector<Waveform> waveforms, bool one_way);
  std::string type() const override { return one_way_ ? "one_way_clutch" : "clutch"; }
  void AddForces(const ElementState& s, LocalVector& f, LocalVector& zdot) const override;
  void ComputeTangent(const ElementState& s, ElementTangent& t) const override;
  void Linearize(const ElementState& s, const LinearizationContext& ctx, ElementTangent& t) const override;
  std::vector<std::string> SignalNames() const override { return {"mode", "fn"}; }
  // "fn": the normal force (N). "mode" is the simulator's (Simulator::Run); here the sliding
  // law's: +1, -1 or 0 by the sign of w_rel, 2 disengaged.
  double Signal(const std::string& name, const ElementState& s) const override;
  std::vector<double> EventTimes(const double* p) const override { return WaveformsCorners(waveforms_); }
  bool HasAperiodicSignals() const override { return !waveforms_.empty(); }
  const StickSlipLaw* AsStickSlip() const override { return this; }

  bool OneWay() const override { return one_way_; }
  double NormalForce(const double* p, double t) const override;
  double EngagementMargin(const double* p, double t) const override { return Margin(p, NormalForce(p, t)); }
  double SlidingTorque(const double* p, double t, double slip) const override;
  double SlidingSlope(const double* p, double t, double slip) const override;
  double BreakAwayTorque(const double* p, double t, int direction) const override;

 private:
  Indices idx_;
  // The engagement margin of normal force fn (StickSlipLaw::EngagementMargin), and the normal
  // force where engaged, else 0: one evaluation of the waveforms for each use.
  double Margin(const double* p, double fn) const { return fn - 1e-12 * p[idx_.fn_max]; }
  double EngagedForce(const double* p, double t) const {
    const double fn = NormalForce(p, t);
    return Margin(p, fn) > 0 ? fn : 0.0;
  }
  double engagement_;               // constant part of e(t)
  std::vector<Waveform> waveforms_; // e(t) = engagement_ + their sum
  bool one_way_;
};

// The stuck state of a two-way clutch as a constraint (its two nodes turn as one; Constraint::
// HeldStickSlip): what the linear analysis and the steady state see of an engaged clutch.
class HeldClutch : public Constraint {
 public:
  HeldClutch(std::string name, std::vector<int> ports, const Clutch* clutch)
      : Constraint(std::move(name), std::move(ports)), clutch_(clutch) {}
  std::string type() const override { return "clutch"; }
  std::vector<std::vector<double>> Equations(const double*) const override { return {{1.0, -1.0}}; }
  const StickSlipLaw* HeldStickSlip() const override { return clutch_; }

 private:
  const Clutch* clutch_;
};

void BuildClutch(ElementBuilder& b);
void BuildOneWayClutch(ElementBuilder& b);

}  // namespace ttfit::models
