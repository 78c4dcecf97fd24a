// Ideal gear constraint (Modelica IdealGear): theta_a = ratio * theta_b, tau_b = ratio * tau_a.
// With a `support` node (the housing, e.g. an elastically mounted gearbox; Modelica's
// useSupport) the angles are relative to it, theta_a - theta_s = ratio (theta_b - theta_s), and
// the housing takes the reaction torque: tau_s = -(tau_a + tau_b) (the constraint's forces are
// its coefficients 1, -ratio, ratio - 1 times one multiplier).
#pragma once

#include "models/element.hpp"
#include "models/element_builder.hpp"

namespace ttfit::models {

class IdealGear : public Constraint {
 public:
  IdealGear(std::string name, std::vector<int> ports, int ratio_index)
      : Constraint(std::move(name), std::move(ports)), ratio_(UseParameter(ratio_index)) {}
  std::string type() const override { return "gear"; }
  // ports: a, b[, support]
  std::vector<std::vector<double>> Equations(const double* p) const override {
    if (ports().size() == 3) return {{1.0, -p[ratio_], p[ratio_] - 1.0}};
    return {{1.0, -p[ratio_]}};
  }

 private:
  int ratio_;
};

void BuildGear(ElementBuilder& b);

}  // namespace ttfit::models
