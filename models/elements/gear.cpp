#include "models/elements/gear.hpp"

namespace ttfit::models {

void BuildGear(ElementBuilder& b) {
  auto ports = b.Nodes("between", 2);
  const int g = b.Parameter("ratio", Quantity::Dimensionless, Sign::Positive);
  b.Emit(std::make_unique<IdealGear>(b.name(), ports, g));
}

}  // namespace ttfit::models
