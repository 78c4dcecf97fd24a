// Structural (hysteretic) damping across a stiffness element, as an equivalent viscous
// damper (dissertation eq. 3.3): c = eta * k / omega_ref, tau = c (w_a - w_b). It follows the
// stiffness of the element it sits across, so fitting that stiffness keeps eta fixed.
#pragma once

#include "models/element.hpp"
#include "models/element_builder.hpp"

namespace ttfit::models {

class StructuralDamper : public Element {
 public:
  StructuralDamper(std::string name, std::vector<int> ports, int k_index, int eta_index, int wref_index);
  std::string type() const override { return "structural_damper"; }
  void AddForces(const ElementState& s, LocalVector& f, LocalVector& zdot) const override;
  void ComputeTangent(const ElementState& s, ElementTangent& t) const override;
  double Damping(const double* p) const { return p[eta_] * p[k_] / p[wref_]; }

 private:
  int k_, eta_, wref_;
};

void BuildStructuralDamper(ElementBuilder& b);

}  // namespace ttfit::models
