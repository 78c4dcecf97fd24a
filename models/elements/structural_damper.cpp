#include "models/elements/structural_damper.hpp"

#include "models/elements/linear_link.hpp"

#include <fmt/core.h>

namespace ttfit::models {

StructuralDamper::StructuralDamper(std::string name, std::vector<int> ports, ScalarOrTable k, Stiffening law, int eta_index,
                                   int wref_index)
    : Element(std::move(name), std::move(ports)), k_(std::move(k)), law_(law), eta_(eta_index), wref_(wref_index) {
  if (k_.is_table) {
    for (int i : k_.y_indices) UseParameter(i);
  } else {
    UseParameter(k_.scalar_index);
  }
  if (law_.present()) {
    UseParameter(law_.a);
    UseParameter(law_.ref);
  }
  UseParameter(eta_);
  UseParameter(wref_);
}

void StructuralDamper::AddForces(const ElementState& s, LocalVector& f, LocalVector&) const {
  const double tau = Damping(s.p, LinearLink::MeanSpeed(s)) * (s.w[0] - s.w[1]);
  f[0] -= tau;
  f[1] += tau;
}

void StructuralDamper::ComputeTangent(const ElementState& s, ElementTangent& t) const {
  t.Resize(2, 0);
  const double c = Damping(s.p, LinearLink::MeanSpeed(s));
  t.C << c, -c, -c, c;
}

void BuildStructuralDamper(ElementBuilder& b) {
  const ConfigNode across = b.spec().Child("across");
  const std::string target = across.Scalar();
  const Element* e = b.FindElement(target);
  if (!e) across.Fail(fmt::format("undefined element '{}'", target));
  const auto* link = dynamic_cast<const LinearLink*>(e);
  ScalarOrTable k;
  Stiffening law;
  if (link && link->has_k()) {
    k = link->stiffness();
    law = link->stiffening();
  } else if (auto idx = b.parameters().Find(target + ".stiffness")) {
    // Any element exposing a "<target>.stiffness" parameter will do.
    k.scalar_index = *idx;
  }
  if (!k.is_table && k.scalar_index < 0) {
    across.Fail(fmt::format("element '{}' has no stiffness to be structural damping across", target));
  }
  const int eta = b.Parameter("loss_factor", Quantity::Dimensionless, Sign::NonNegative);
  const int wref = b.Parameter("reference", Quantity::AngularSpeed, Sign::Positive, 2.0 * kPi * 70.0);
  b.Emit(std::make_unique<StructuralDamper>(b.name(), e->ports(), std::move(k), law, eta, wref));
}

}  // namespace ttfit::models
