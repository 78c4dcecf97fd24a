#include "models/elements/pinned.hpp"

namespace ttfit::models {

void BuildPinned(ElementBuilder& b) {
  const ConfigNode c = b.spec().Child("nodes");
  std::vector<int> ports;
  for (const auto& item : c.Items()) ports.push_back(b.NodeByName(item, item.Scalar()));
  if (ports.size() < 2) c.Fail("pinned needs at least two nodes");
  b.Emit(std::make_unique<Pinned>(b.name(), ports));
}

}  // namespace ttfit::models
