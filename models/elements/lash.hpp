// Lash (elasto-backlash, Modelica.Mechanics.Rotational.Components.ElastoBacklash semantics)
// between two nodes. With phi = phi_a - phi_b, w = w_a - w_b (port 0 minus port 1, as the
// linear links) and the total backlash b:
//   |phi| <= b/2:  tau = 0
//   phi  >  b/2:  tau_c = k (phi - b/2), tau_d = c w;  tau = 0 if tau_c + tau_d <= 0,
//                 else tau_c + min(tau_c, tau_d)
//   phi  < -b/2:  tau_c = k (phi + b/2), tau_d = c w;  tau = 0 if tau_c + tau_d >= 0,
//                 else tau_c + max(tau_c, tau_d)
// The element never pulls and its damping torque never exceeds its spring torque. The torque
// acts -tau on port 0 and +tau on port 1 (the carried torque is tau).
//
// Linearisation for the linear FRF (Linearize): the single-tone dual-input describing function
// of the dead zone. With a relative angle p + A sin(theta) (A = the describing speed's amplitude
// over the frequency) the lash is engaged where |p + A sin(theta)| > b/2, and its first harmonic
// is that of a spring k and a damper c acting over the engaged part of the cycle:
//   K = k F, C = c F,  F = g(u1) + g(u2),  u1 = (b/2 - p) / A,  u2 = (b/2 + p) / A,
//   g(u) = ((pi/2 - asin u) - u sqrt(1 - u^2)) / pi  for |u| <= 1, 0 above, 1 below
// (the spring's sin^2 and the damper's cos^2 weights over the engaged arc integrate to the same
// fraction). The mean deflection p is not the static one: the vibration rectifies through the
// gap, so p is solved for the mean torque the static state carries through the lash,
// k A (m(u1) - m(u2)) = tau_0, m(u) = (2 sqrt(1 - u^2) - u (pi - 2 asin u)) / (2 pi) (0 above
// 1, -u below -1) - a lash in series keeps carrying the mean torque, and an unloaded one stays
// centred (its angle inside the gap is free at rest; a lash held off-centre by a parallel path
// is taken as centred too). Without an amplitude (the describing-function solver's start) it is the exact
// tangent: engaged (k, c) if |phi0| > b/2, open otherwise. A preloaded lash whose amplitude stays
// inside its engaged side (A <= |phi0| - b/2), and one without backlash, are exactly linear
// (F = 1). The describing function leaves out the two limits of the time law (it never pulls,
// and its damping never exceeds its spring torque), which act only at the edge of contact.
//
// Multi-tone records (SampledTorque, models/describing.hpp): the same law, k and c acting over
// the engaged part, sampled over the record's common period at the relative angle p + x(t) the
// record's tones (and the harmonic balance's lines) make; p keeps the mean spring torque at
// tau_0 as above (centred when unloaded). With one tone its coefficients are k F and c F.
#pragma once

#include "models/element.hpp"
#include "models/element_builder.hpp"

namespace ttfit::models {

class Lash : public Element {
 public:
  Lash(std::string name, std::vector<int> ports, int k_index, int c_index, int b_index);
  std::string type() const override { return "lash"; }
  void AddForces(const ElementState& s, LocalVector& f, LocalVector& zdot) const override;
  void ComputeTangent(const ElementState& s, ElementTangent& t) const override;
  // The steady-state solver's passes (ElementState::steady_branch): the gap closed (k phi), or
  // one side's branch k (phi -+ b/2) extended across it.
  bool HasGap() const override { return true; }
  bool SmoothForFixedStep() const override { return false; }
  void Linearize(const ElementState& s, const LinearizationContext& ctx, ElementTangent& t) const override;
  bool IsCompliant() const override { return true; }
  bool IsAmplitudeDependent() const override { return true; }
  bool HasTanhLaw() const override { return false; }
  bool HasSampledLaw() const override { return true; }
  void SampledTorque(const ElementState& s, std::span<const double> x, std::span<const double> v,
                     std::span<double> tau) const override;
  bool SampledLawIsLinear(const ElementState& s, double X, double& k, double& c) const override;
  double CarriedTorque(const ElementState& s) const override;

  // The describing function above for half-backlash h, mean deflection p and amplitude A > 0:
  // the engaged fraction F, and the mean torque per unit k.
  static double EngagedFraction(double h, double p, double A);
  static double MeanTorquePerStiffness(double h, double p, double A);
  // The mean deflection p at which the lash carries mean torque tau0 at amplitude A (k > 0).
  static double MeanDeflection(double k, double h, double tau0, double A);

  // Torque and its partial derivatives in the relative angle and speed.
  struct Law {
    double tau = 0, dtau_dphi = 0, dtau_dw = 0;
  };
  static Law Evaluate(double k, double c, double b, double phi, double w);

 private:
  // The law at s: Evaluate, or during the steady-state solver's passes the pass law.
  Law At(const ElementState& s) const;
  int k_, c_, b_;
};

void BuildLash(ElementBuilder& b);

}  // namespace ttfit::models
