// Centrifugal pendulum absorber (chapter 5, physics.md) on a host node: a point mass m
// (count pendulums in unison, m = count * mass) on an arm r hinged at pivot radius R, with
// one extra coordinate psi (pendulum angle relative to the host). Exact equations
// (w = absolute host speed):
//   M(psi) = [ m(R^2 + r^2 + 2 R r cos psi)   m(r^2 + R r cos psi) ]
//            [ m(r^2 + R r cos psi)           m r^2                ]
//   host force     + m R r sin psi (2 w psi' + psi'^2)
//   pendulum force - m R r w^2 sin psi - c(Omega) psi' - F_p tanh(psi' / w_s)
// with Omega the host's mean speed. With `order` n given instead of `arm`, r = R / n^2 (eq. 5.6).
// Linearised about w = Omega, psi = 0:  m r^2 psi'' + c psi' + m R r Omega^2 psi = -m(r^2 + R r) theta''
// and host inertia + m (R + r)^2; the pendulum friction enters through its describing function
// at the amplitude of psi' (LinearizationContext::rel_speed_amplitude for this element).
// Pinned (the model's `pinned:` list, chapter 5's pinned-CPA build): psi = 0 held, so no extra
// coordinate and no forces; the pendulums' inertia m (R + r)^2 is lumped into the host.
#pragma once

#include "models/element.hpp"
#include "models/element_builder.hpp"

#include <cmath>

namespace ttfit::models {

class Cpa : public Element {
 public:
  struct Indices {
    int mass = -1, pivot_radius = -1, arm = -1, order = -1;  // exactly one of arm / order
    ScalarOrTable damping;
    int friction = -1, slip_speed = -1;                      // -1: no friction key
    double count = 1;
    bool pinned = false;
  };
  Cpa(std::string name, int host, Indices idx);
  std::string type() const override { return "cpa"; }
  int NumExtraDofs() const override { return idx_.pinned ? 0 : 1; }
  std::vector<std::string> ExtraDofNames() const override {
    return idx_.pinned ? std::vector<std::string>{} : std::vector<std::string>{"psi"};
  }
  void AddForces(const ElementState& s, LocalVector& f, LocalVector& zdot) const override;
  bool HasMass() const override { return true; }
  bool SmoothForFixedStep() const override { return false; }
  void AddMass(const ElementState& s, LocalMatrix& M) const override;
  void ComputeTangent(const ElementState& s, ElementTangent& t) const override;
  void Linearize(const ElementState& s, const LinearizationContext& ctx, ElementTangent& t) const override;
  bool IsAmplitudeDependent() const override { return idx_.friction >= 0 && !idx_.pinned; }
  TanhLaw DescribingLaw(const ElementState& s) const override {
    return IsAmplitudeDependent() ? TanhLaw{FrictionTorque(s.p), s.p[idx_.slip_speed]} : TanhLaw{};
  }
  std::vector<std::string> SignalNames() const override {
    return idx_.pinned ? std::vector<std::string>{} : std::vector<std::string>{"psi", "psi_rate"};
  }
  bool pinned() const { return idx_.pinned; }
  // Eq. 5.7 of the dissertation (section 5.4.3): the viscous damping that gives the pendulum
  // equation  m r^2 psi'' + c psi' + m R r Omega^2 psi = 0  the damping ratio zeta, with the
  // measured tuning order n_exp in place of sqrt(R / r):  c = 2 zeta Omega m r^2 n_exp
  // (Omega: host speed, rad/s; m: all pendulums; r: the arm, R / order^2 when `order` is given).
  double DampingFromZeta(const double* p, double zeta, double host_speed, double measured_order) const {
    const double r = Arm(p);
    return 2.0 * zeta * std::abs(host_speed) * TotalMass(p) * r * r * measured_order;
  }
  double Signal(const std::string& name, const ElementState& s) const override;

  double TotalMass(const double* p) const { return idx_.count * p[idx_.mass]; }
  double PivotRadius(const double* p) const { return p[idx_.pivot_radius]; }
  double Arm(const double* p) const;
  // Tuning order sqrt(R / r).
  double Order(const double* p) const;
  double Damping(const double* p, double host_mean_speed) const {
    return idx_.pinned ? 0.0 : idx_.damping.Evaluate(p, host_mean_speed);
  }

 private:
  double FrictionTorque(const double* p) const { return idx_.friction >= 0 ? p[idx_.friction] : 0.0; }
  Indices idx_;
};

void BuildCpa(ElementBuilder& b);

}  // namespace ttfit::models
