// Linear spring, damper and spring-damper between two nodes (or a node and ground):
//   tau = k (phi_a - phi_b) + c (w_a - w_b), applied +tau on b and -tau on a.
// A spring's stiffness may be a table over the mean speed (arc springs pressed into their
// guides by centrifugal force stiffen with speed): k = k(Omega), Omega the mean of the ports'
// mean speeds at the operating point, interpolated linearly and clamped (like friction.torque),
// and may carry the two-parameter stiffening law k(Omega) = k (1 + a (Omega / Omega_ref)^2)
// (`stiffening`, models::Stiffening), on a constant or a table.
#pragma once

#include "models/element.hpp"
#include "models/element_builder.hpp"

namespace ttfit::models {

class LinearLink : public Element {
 public:
  // k: the stiffness (scalar_index -1 and no table: none); c_index: parameter index or -1.
  LinearLink(std::string name, std::vector<int> ports, std::string type, ScalarOrTable k, int c_index,
             Stiffening stiffening = {});
  std::string type() const override { return type_; }
  void AddForces(const ElementState& s, LocalVector& f, LocalVector& zdot) const override;
  void ComputeTangent(const ElementState& s, ElementTangent& t) const override;
  bool IsCompliant() const override { return has_k(); }
  // The stiffness law (scalar or table over mean speed); none when !has_k().
  const ScalarOrTable& stiffness() const { return k_; }
  const Stiffening& stiffening() const { return law_; }
  // The stiffness at mean speed omega (0 when !has_k()).
  double Stiffness(const double* p, double omega) const {
    return has_k() ? k_.Evaluate(p, omega) * law_.Factor(p, omega) : 0.0;
  }
  bool has_k() const { return k_.is_table || k_.scalar_index >= 0; }
  int damping_index() const { return c_; }
  static double MeanSpeed(const ElementState& s) { return 0.5 * (s.mean_w[0] + s.mean_w[1]); }

 private:
  std::string type_;
  ScalarOrTable k_;
  int c_;
  Stiffening law_;
};

void BuildSpring(ElementBuilder& b);
void BuildDamper(ElementBuilder& b);
void BuildSpringDamper(ElementBuilder& b);

}  // namespace ttfit::models
