#include "models/elements/linear_link.hpp"

namespace ttfit::models {

LinearLink::LinearLink(std::string name, std::vector<int> ports, std::string type, ScalarOrTable k, int c_index,
                       Stiffening stiffening)
    : Element(std::move(name), std::move(ports)), type_(std::move(type)), k_(std::move(k)), c_(c_index), law_(stiffening) {
  if (k_.is_table) {
    for (int i : k_.y_indices) UseParameter(i);
  } else if (k_.scalar_index >= 0) {
    UseParameter(k_.scalar_index);
  }
  if (c_ >= 0) UseParameter(c_);
  if (law_.present()) {
    UseParameter(law_.a);
    UseParameter(law_.ref);
  }
}

void LinearLink::AddForces(const ElementState& s, LocalVector& f, LocalVector&) const {
  double tau = 0;
  if (has_k()) tau += Stiffness(s.p, MeanSpeed(s)) * (s.phi[0] - s.phi[1]);
  if (c_ >= 0) tau += s.p[c_] * (s.w[0] - s.w[1]);
  f[0] -= tau;
  f[1] += tau;
}

void LinearLink::ComputeTangent(const ElementState& s, ElementTangent& t) const {
  t.Resize(2, 0);
  // the mean speed is a property of the operating point, not of the state: no extra term
  const double k = Stiffness(s.p, MeanSpeed(s));
  const double c = c_ >= 0 ? s.p[c_] : 0.0;
  t.K << k, -k, -k, k;
  t.C << c, -c, -c, c;
}

void BuildSpring(ElementBuilder& b) {
  auto ports = b.Nodes("between", 2);
  ScalarOrTable k = b.ParameterOrTable("stiffness", Quantity::Stiffness, Sign::Positive);
  const Stiffening law = b.OptionalStiffening();
  b.Emit(std::make_unique<LinearLink>(b.name(), ports, "spring", std::move(k), -1, law));
}

void BuildDamper(ElementBuilder& b) {
  auto ports = b.Nodes("between", 2);
  const int c = b.Parameter("damping", Quantity::Damping, Sign::NonNegative);
  b.Emit(std::make_unique<LinearLink>(b.name(), ports, "damper", ScalarOrTable{}, c));
}

void BuildSpringDamper(ElementBuilder& b) {
  auto ports = b.Nodes("between", 2);
  ScalarOrTable k;
  k.scalar_index = b.Parameter("stiffness", Quantity::Stiffness, Sign::Positive);
  const int c = b.Parameter("damping", Quantity::Damping, Sign::NonNegative);
  b.Emit(std::make_unique<LinearLink>(b.name(), ports, "spring_damper", std::move(k), c));
}

}  // namespace ttfit::models
