#include "models/elements/gear.hpp"

#include <fmt/core.h>

namespace ttfit::models {

void BuildGear(ElementBuilder& b) {
  auto ports = b.Nodes("between", 2);
  const int g = b.Parameter("ratio", Quantity::Dimensionless, Sign::Positive);
  if (auto s = b.spec().Optional("support")) {
    const int support = b.NodeByName(*s, s->Scalar());
    if (support != kGround) {  // a support on ground is the plain gear
      if (support == ports[0] || support == ports[1]) {
        s->Fail(fmt::format("support '{}' is one of the gear's own nodes: the housing is a third node (or ground)", s->Scalar()));
      }
      ports.push_back(support);
    }
  }
  b.Emit(std::make_unique<IdealGear>(b.name(), ports, g));
}

}  // namespace ttfit::models
