// Tanh-regularised Coulomb friction between two nodes (physics.md, dissertation ch. 3):
//   tau = F(Omega) tanh((w_a - w_b) / w_s),  applied -tau on a, +tau on b,
// F a constant or a table against the element's mean speed Omega (average of its ports' mean
// speeds), interpolated linearly and clamped at the ends. For the linear TTFRF it is replaced
// by its describing function at the relative-speed amplitude V (sinusoidal relative speed):
//   c_eq(V) = (1/(pi V)) int_0^{2 pi} F tanh(V sin x / w_s) sin x dx
//           = (4 F / (pi V)) g(V / w_s),  g(a) = int_0^{pi/2} tanh(a sin x) sin x dx,
// with c_eq -> F / w_s (V -> 0) and c_eq -> 4 F / (pi V) (V >> w_s).
#pragma once

#include "models/element.hpp"
#include "models/element_builder.hpp"

namespace ttfit::models {

class Friction : public Element {
 public:
  Friction(std::string name, std::vector<int> ports, ScalarOrTable torque, int slip_speed_index);
  std::string type() const override { return "friction"; }
  void AddForces(const ElementState& s, LocalVector& f, LocalVector& zdot) const override;
  void ComputeTangent(const ElementState& s, ElementTangent& t) const override;
  void Linearize(const ElementState& s, const LinearizationContext& ctx, ElementTangent& t) const override;
  bool IsAmplitudeDependent() const override { return true; }
  TanhLaw DescribingLaw(const ElementState& s) const override { return {FrictionTorque(s.p, MeanSpeed(s)), s.p[ws_]}; }

  // Friction torque level F (N m) at mean speed omega (rad/s).
  double FrictionTorque(const double* p, double omega_rad_s) const { return torque_.Evaluate(p, omega_rad_s); }
  // Equivalent viscous damping (N m s/rad) at relative-speed amplitude V (rad/s); V NaN gives
  // the starting guess (see StartingAmplitude).
  double EquivalentDamping(const double* p, double omega_rad_s, double V) const;

 private:
  static double MeanSpeed(const ElementState& s) { return 0.5 * (s.mean_w[0] + s.mean_w[1]); }
  ScalarOrTable torque_;
  int ws_;
};

// g(a) = int_0^{pi/2} tanh(a sin x) sin x dx (composite Gauss-Legendre on panels graded
// towards x = 0, where tanh(a sin x) turns over within ~1/a; relative error < 1e-13).
double TanhDescribingIntegral(double a);
// The same g(a) from a table built once per process (quintic Hermite in ln a; series and
// asymptote outside 1e-3 <= a <= 1e6): relative error < 1e-12, a few ns per call. Used by the
// describing function, which the fixed point of every linear TTFRF evaluates many times.
double TanhDescribingIntegralFast(double a);
// Describing-function damping of F tanh(v / w_s) at relative-speed amplitude V.
double TanhFrictionDescribingDamping(double F, double w_s, double V);

void BuildFriction(ElementBuilder& b);

}  // namespace ttfit::models
