#include "models/network.hpp"

#include <fmt/core.h>

namespace ttfit::models {

void Network::Finalize() {
  num_coords_ = num_nodes();
  num_states_ = 0;
  first_extra_.clear();
  first_state_.clear();
  for (const auto& e : elements) {
    first_extra_.push_back(num_coords_);
    num_coords_ += e->NumExtraDofs();
    first_state_.push_back(num_states_);
    num_states_ += e->NumStates();
  }
}

int Network::LocalCoord(int element, int local) const {
  const auto& e = *elements[static_cast<size_t>(element)];
  if (local < e.num_ports()) return e.ports()[static_cast<size_t>(local)];
  return first_extra(element) + (local - e.num_ports());
}

std::string Network::CoordName(int coord) const {
  if (coord < num_nodes()) return nodes[static_cast<size_t>(coord)].name;
  for (size_t i = 0; i < elements.size(); ++i) {
    const int f = first_extra_[i];
    const int n = elements[i]->NumExtraDofs();
    if (coord >= f && coord < f + n) {
      const auto names = elements[i]->ExtraDofNames();
      return elements[i]->name() + "." + (names.size() > static_cast<size_t>(coord - f) ? names[static_cast<size_t>(coord - f)] : "dof");
    }
  }
  return fmt::format("coord{}", coord);
}

std::optional<int> Network::FindNode(const std::string& n) const {
  for (size_t i = 0; i < nodes.size(); ++i) {
    if (nodes[i].name == n) return static_cast<int>(i);
  }
  return std::nullopt;
}

std::optional<int> Network::FindElement(const std::string& n) const {
  for (size_t i = 0; i < elements.size(); ++i) {
    if (elements[i]->name() == n) return static_cast<int>(i);
  }
  return std::nullopt;
}

std::optional<int> Network::FindSensor(const std::string& n) const {
  for (size_t i = 0; i < sensors.size(); ++i) {
    if (sensors[i].name == n) return static_cast<int>(i);
  }
  return std::nullopt;
}

}  // namespace ttfit::models
