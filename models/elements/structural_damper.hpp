// Structural (hysteretic) damping across a stiffness element, as an equivalent viscous
// damper (dissertation eq. 3.3): c = eta * k / omega_ref, tau = c (w_a - w_b). It follows the
// stiffness of the element it sits across, so fitting that stiffness keeps eta fixed; across a
// spring whose stiffness is a table over mean speed, or carries the stiffening law, it follows
// k(Omega).
#pragma once

#include "models/element.hpp"
#include "models/element_builder.hpp"

namespace ttfit::models {

class StructuralDamper : public Element {
 public:
  StructuralDamper(std::string name, std::vector<int> ports, ScalarOrTable k, Stiffening law, int eta_index, int wref_index);
  std::string type() const override { return "structural_damper"; }
  void AddForces(const ElementState& s, LocalVector& f, LocalVector& zdot) const override;
  void ComputeTangent(const ElementState& s, ElementTangent& t) const override;
  // c at the mean speed omega (rad/s) of the operating point.
  double Damping(const double* p, double omega) const {
    return p[eta_] * k_.Evaluate(p, omega) * law_.Factor(p, omega) / p[wref_];
  }

 private:
  ScalarOrTable k_;
  Stiffening law_;
  int eta_, wref_;
};

void BuildStructuralDamper(ElementBuilder& b);

}  // namespace ttfit::models
