// Simple planetary gear set as a constraint among sun, ring and carrier (eqs. 2.2-2.3):
//   (S + R) theta_carrier = S theta_sun + R theta_ring      (S, R: tooth counts)
// Any member may be "ground" (held) or "free" (a massless member: no torque can be carried,
// so the set imposes nothing). With `support: NODE` the held member is held by that node (the
// housing; the equation is invariant to turning all three together, so the housing takes the
// reaction torque). With the ring held the carrier turns at S/(S+R) of the sun
// (G_sun), with the sun held at R/(S+R) of the ring (G_ring).
#pragma once

#include "models/element.hpp"
#include "models/element_builder.hpp"

namespace ttfit::models {

class Planetary : public Constraint {
 public:
  // ports: sun, ring, carrier (kGround where held).
  Planetary(std::string name, std::vector<int> ports, int sun_teeth_index, int ring_teeth_index)
      : Constraint(std::move(name), std::move(ports)),
        sun_(UseParameter(sun_teeth_index)),
        ring_(UseParameter(ring_teeth_index)) {}
  std::string type() const override { return "planetary"; }
  std::vector<std::vector<double>> Equations(const double* p) const override {
    const double s = p[sun_], r = p[ring_];
    return {{-s, -r, s + r}};
  }

 private:
  int sun_, ring_;
};

void BuildPlanetary(ElementBuilder& b);

}  // namespace ttfit::models
