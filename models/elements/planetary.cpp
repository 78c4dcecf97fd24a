#include "models/elements/planetary.hpp"

#include <fmt/core.h>

namespace ttfit::models {

void BuildPlanetary(ElementBuilder& b) {
  const int zs = b.Parameter("sun_teeth", Quantity::Dimensionless, Sign::Positive);
  const int zr = b.Parameter("ring_teeth", Quantity::Dimensionless, Sign::Positive);
  const double s = b.parameters()[zs], r = b.parameters()[zr];
  if (!(r > s)) {
    b.spec().Child("ring_teeth").Fail(fmt::format("ring_teeth ({}) must exceed sun_teeth ({}): tooth counts inverted?", r, s));
  }
  std::vector<int> ports;
  int held = 0;
  bool free = false;
  for (const char* member : {"sun", "ring", "carrier"}) {
    const ConfigNode c = b.spec().Child(member);
    const std::string n = c.Scalar();
    if (n == "free") {
      free = true;
      ports.push_back(kGround);
      continue;
    }
    const int idx = b.NodeByName(c, n);
    if (idx == kGround) ++held;
    ports.push_back(idx);
  }
  if (held > 1) b.spec().Fail("at most one planetary member may be held by ground");
  if (free) return;  // a massless free member carries no torque: no constraint
  b.Emit(std::make_unique<Planetary>(b.name(), ports, zs, zr));
}

}  // namespace ttfit::models
