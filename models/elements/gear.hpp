// Ideal gear constraint (Modelica IdealGear): theta_a = ratio * theta_b, tau_b = ratio * tau_a.
#pragma once

#include "models/element.hpp"
#include "models/element_builder.hpp"

namespace ttfit::models {

class IdealGear : public Constraint {
 public:
  IdealGear(std::string name, std::vector<int> ports, int ratio_index)
      : Constraint(std::move(name), std::move(ports)), ratio_(UseParameter(ratio_index)) {}
  std::string type() const override { return "gear"; }
  std::vector<std::vector<double>> Equations(const double* p) const override { return {{1.0, -p[ratio_]}}; }

 private:
  int ratio_;
};

void BuildGear(ElementBuilder& b);

}  // namespace ttfit::models
