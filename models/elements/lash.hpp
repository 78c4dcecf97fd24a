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
// Linearisation for the linear FRF (Linearize): the exact tangent at the operating point,
// with w = 0 there: engaged (k, c) if |phi0| > b/2, open (0, 0) otherwise, including the
// edge |phi0| = b/2. A describing function is not used: a lash with no preload opens the
// link in the linear model.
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
  void Linearize(const ElementState& s, const LinearizationContext& ctx, ElementTangent& t) const override;
  bool IsCompliant() const override { return true; }
  double CarriedTorque(const ElementState& s) const override;

  // Torque and its partial derivatives in the relative angle and speed.
  struct Law {
    double tau = 0, dtau_dphi = 0, dtau_dw = 0;
  };
  static Law Evaluate(double k, double c, double b, double phi, double w);

 private:
  int k_, c_, b_;
};

void BuildLash(ElementBuilder& b);

}  // namespace ttfit::models
