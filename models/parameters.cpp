#include "models/parameters.hpp"

#include <fmt/core.h>

#include <cmath>
#include <stdexcept>

namespace ttfit::models {

const char* FormName(ValueLocation::Form form) {
  switch (form) {
    case ValueLocation::Form::Derived: return "derived";
    case ValueLocation::Form::Default: return "default";
    case ValueLocation::Form::Scalar: return "scalar";
    case ValueLocation::Form::ListItem: return "list item";
    case ValueLocation::Form::StringTable: return "string table";
    case ValueLocation::Form::ValuesUnitMap: return "values/unit map";
    case ValueLocation::Form::Inherited: return "inherited from the base";
  }
  return "?";
}

int ParameterSet::Add(ParameterInfo info, double value_si) {
  if (Find(info.path)) {
    throw std::invalid_argument(fmt::format("{}: parameter '{}' defined twice", info.source, info.path));
  }
  values_.push_back(value_si);
  infos_.push_back(std::move(info));
  return size() - 1;
}

std::optional<int> ParameterSet::Find(const std::string& path) const {
  for (size_t i = 0; i < infos_.size(); ++i) {
    if (infos_[i].path == path) return static_cast<int>(i);
  }
  return std::nullopt;
}

int ParameterSet::Index(const std::string& path) const {
  if (auto i = Find(path)) return *i;
  // Suggest parameters of the same element to help the user.
  std::string hint;
  const auto dot = path.find('.');
  const std::string owner = path.substr(0, dot);
  for (const auto& info : infos_) {
    if (info.path.rfind(owner + ".", 0) == 0) hint += (hint.empty() ? "" : ", ") + info.path;
  }
  if (hint.empty()) {
    throw std::invalid_argument(fmt::format("unknown parameter path '{}' (no element or node '{}')", path, owner));
  }
  throw std::invalid_argument(fmt::format("unknown parameter path '{}' (known: {})", path, hint));
}

std::vector<int> ParameterSet::TableKnots(const std::string& prefix) const {
  std::vector<int> out;
  const std::string p = prefix + "[";
  for (size_t i = 0; i < infos_.size(); ++i) {
    if (infos_[i].path.rfind(p, 0) == 0) out.push_back(static_cast<int>(i));
  }
  return out;
}

void ParameterSet::Set(const std::string& path, double value_si) { SetByIndex(Index(path), value_si); }

void ParameterSet::SetByIndex(int i, double value_si) {
  const auto& info = infos_.at(static_cast<size_t>(i));
  if (!std::isfinite(value_si)) {
    throw std::invalid_argument(fmt::format("parameter '{}': value {} is not finite", info.path, value_si));
  }
  if (info.positive && !(value_si > 0)) {
    throw std::invalid_argument(fmt::format("parameter '{}': value {} must be > 0", info.path, value_si));
  }
  if (info.non_negative && value_si < 0) {
    throw std::invalid_argument(fmt::format("parameter '{}': value {} must be >= 0", info.path, value_si));
  }
  values_[static_cast<size_t>(i)] = value_si;
}

void ParameterSet::Validate() const {
  for (int i = 0; i < size(); ++i) {
    const auto& info = infos_[static_cast<size_t>(i)];
    const double v = values_[static_cast<size_t>(i)];
    if (!std::isfinite(v) || (info.positive && !(v > 0)) || (info.non_negative && v < 0)) {
      throw std::invalid_argument(fmt::format("{}: parameter '{}' has invalid value {}{}", info.source, info.path, v,
                                              info.positive ? " (must be > 0)" : info.non_negative ? " (must be >= 0)" : ""));
    }
  }
}

}  // namespace ttfit::models
