// Linear spring, damper and spring-damper between two nodes (or a node and ground):
//   tau = k (phi_a - phi_b) + c (w_a - w_b), applied +tau on b and -tau on a.
#pragma once

#include "models/element.hpp"
#include "models/element_builder.hpp"

namespace ttfit::models {

class LinearLink : public Element {
 public:
  // k_index / c_index: parameter indices, or -1 when absent.
  LinearLink(std::string name, std::vector<int> ports, std::string type, int k_index, int c_index);
  std::string type() const override { return type_; }
  void AddForces(const ElementState& s, LocalVector& f, LocalVector& zdot) const override;
  void ComputeTangent(const ElementState& s, ElementTangent& t) const override;
  bool IsCompliant() const override { return k_ >= 0; }
  int stiffness_index() const { return k_; }
  int damping_index() const { return c_; }

 private:
  std::string type_;
  int k_;
  int c_;
};

void BuildSpring(ElementBuilder& b);
void BuildDamper(ElementBuilder& b);
void BuildSpringDamper(ElementBuilder& b);

}  // namespace ttfit::models
