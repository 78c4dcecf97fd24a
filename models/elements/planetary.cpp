#include "models/elements/planetary.hpp"

#include <fmt/core.h>

#include <algorithm>

namespace ttfit::models {

void BuildPlanetary(ElementBuilder& b) {
  const int zs = b.Parameter("sun_teeth", Quantity::Dimensionless, Sign::Positive);
  const int zr = b.Parameter("ring_teeth", Quantity::Dimensionless, Sign::Positive);
  const double s = b.parameters()[zs], r = b.parameters()[zr];
  if (!(r > s)) {
    b.spec().Child("ring_teeth").Fail(fmt::format("ring_teeth ({}) must exceed sun_teeth ({}): tooth counts inverted?", r, s));
  }
  // `support: NODE`: the housing a held member is held by (ground without it)
  int support = kGround;
  if (auto s = b.spec().Optional("support")) support = b.NodeByName(*s, s->Scalar());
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
    int idx = b.NodeByName(c, n);
    if (idx == kGround) ++held, idx = support;
    ports.push_back(idx);
  }
  if (held > 1) b.spec().Fail("at most one planetary member may be held by ground");
  if (support != kGround && std::count(ports.begin(), ports.end(), support) > 1) {
    b.spec().Child("support").Fail(fmt::format("support '{}' is also a member's node: the housing is a node of its own",
                                               b.spec().Child("support").Scalar()));
  }
  if (support != kGround && held == 0) {
    b.spec().Child("support").Fail("support holds the member given as 'ground', and no member is: name the held member 'ground'");
  }
  if (free) return;  // a massless free member carries no torque: no constraint
  b.Emit(std::make_unique<Planetary>(b.name(), ports, zs, zr));
}

}  // namespace ttfit::models
