#include "models/config_node.hpp"

#include "models/error.hpp"
#include "common/yaml_text.hpp"

#include <yaml-cpp/depthguard.h>

#include <fmt/core.h>
#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <fstream>
#include <sstream>

namespace ttfit::models {

ConfigNode ConfigNode::LoadFile(const std::string& file) {
  std::ifstream in(file);
  if (!in) throw ModelError(fmt::format("{}: cannot open file", file));
  std::stringstream ss;
  ss << in.rdbuf();
  return LoadString(ss.str(), file);
}

ConfigNode ConfigNode::LoadString(const std::string& text_in, const std::string& source_name) {
  std::string text = text_in;
  if (auto problem = PrepareYamlText(text)) {
    throw ModelError(fmt::format("{}:{}: {}", source_name, problem->line, problem->message));
  }
  try {
    YAML::Node n = YAML::Load(text);
    if (!n.IsMap()) throw ModelError(fmt::format("{}:1: the file must be a YAML mapping", source_name));
    return ConfigNode(n, source_name, "");
  } catch (const YAML::DeepRecursion& e) {
    throw ModelError(fmt::format("{}:{}: YAML nesting too deep", source_name, e.mark.line + 1));
  } catch (const YAML::Exception& e) {
    throw ModelError(fmt::format("{}:{}: YAML syntax error: {}", source_name, std::max(e.mark.line + 1, 1), e.msg));
  }
}

int ConfigNode::line() const {
  const auto m = node_.Mark();
  return m.line >= 0 ? m.line + 1 : 0;
}

std::string ConfigNode::Where() const {
  return fmt::format("{}:{}: {}", file_, line(), path_.empty() ? "(top level)" : path_);
}

void ConfigNode::Fail(const std::string& message) const {
  throw ModelError(EscapeControl(fmt::format("{}: {}", Where(), message)));
}

bool ConfigNode::Has(const std::string& key) const { return node_.IsMap() && node_[key].IsDefined(); }

static std::string JoinPath(const std::string& a, const std::string& b) { return a.empty() ? b : a + "." + b; }

ConfigNode ConfigNode::Child(const std::string& key) const {
  if (!node_.IsMap()) Fail("expected a mapping");
  YAML::Node c = node_[key];
  if (!c.IsDefined() || c.IsNull()) Fail(fmt::format("missing required key '{}'", key));
  return ConfigNode(c, file_, JoinPath(path_, key), ChildrenInFlow());
}

std::optional<ConfigNode> ConfigNode::Optional(const std::string& key) const {
  if (!node_.IsMap()) return std::nullopt;
  YAML::Node c = node_[key];
  if (!c.IsDefined() || c.IsNull()) return std::nullopt;
  return ConfigNode(c, file_, JoinPath(path_, key), ChildrenInFlow());
}

std::vector<std::pair<std::string, ConfigNode>> ConfigNode::Entries() const {
  if (!node_.IsMap()) Fail("expected a mapping");
  std::vector<std::pair<std::string, ConfigNode>> out;
  for (auto it = node_.begin(); it != node_.end(); ++it) {
    const std::string k = it->first.as<std::string>();
    for (const auto& [seen, _] : out) {
      if (seen == k) {
        ConfigNode(it->first, file_, JoinPath(path_, k)).Fail(fmt::format("duplicate name '{}'", k));
      }
    }
    out.emplace_back(k, ConfigNode(it->second, file_, JoinPath(path_, k), ChildrenInFlow()));
  }
  return out;
}

std::vector<ConfigNode> ConfigNode::Items() const {
  if (!node_.IsSequence()) Fail("expected a list");
  std::vector<ConfigNode> out;
  for (size_t i = 0; i < node_.size(); ++i) {
    out.emplace_back(node_[i], file_, fmt::format("{}[{}]", path_, i), ChildrenInFlow());
  }
  return out;
}

std::string ConfigNode::Scalar() const {
  if (!node_.IsScalar()) Fail("expected a single value");
  return node_.as<std::string>();
}

std::string ConfigNode::String(const std::string& key) const { return Child(key).Scalar(); }

std::string ConfigNode::String(const std::string& key, const std::string& fallback) const {
  auto c = Optional(key);
  return c ? c->Scalar() : fallback;
}

double ConfigNode::Number(const std::string& key) const {
  return Child(key).AsQuantity(models::Quantity::Dimensionless);
}

double ConfigNode::AsQuantity(models::Quantity q) const {
  const std::string s = Scalar();
  try {
    return ParseQuantity(s, q);
  } catch (const std::invalid_argument& e) {
    Fail(e.what());
  }
}

double ConfigNode::Quantity(const std::string& key, models::Quantity q) const { return Child(key).AsQuantity(q); }

double ConfigNode::Quantity(const std::string& key, models::Quantity q, double fallback_si) const {
  auto c = Optional(key);
  return c ? c->AsQuantity(q) : fallback_si;
}

std::vector<double> ConfigNode::QuantityList(models::Quantity q) const {
  // Forms: [1 Nm, 2 Nm]; {values: [1, 2], unit: Nm}; "[1, 2] Nm" (a string).
  if (node_.IsSequence()) {
    std::vector<double> out;
    for (const auto& item : Items()) out.push_back(item.AsQuantity(q));
    return out;
  }
  if (node_.IsMap()) {
    CheckKeys({"values", "unit"});
    const std::string unit = String("unit", "");
    double factor = 1.0;
    try {
      factor = UnitFactor(unit, q);
    } catch (const std::invalid_argument& e) {
      Child("unit").Fail(e.what());
    }
    std::vector<double> out;
    for (const auto& item : Child("values").Items()) out.push_back(item.AsQuantity(models::Quantity::Dimensionless) * factor);
    return out;
  }
  if (node_.IsScalar()) {
    const std::string s = Scalar();
    const auto open = s.find('[');
    const auto close = s.find(']');
    if (open == std::string::npos || close == std::string::npos || close < open) {
      Fail(fmt::format("expected a list of {} values", QuantityName(q)));
    }
    std::string unit = s.substr(close + 1);
    double factor = 1.0;
    try {
      factor = UnitFactor(unit, q);
    } catch (const std::invalid_argument& e) {
      Fail(e.what());
    }
    std::vector<double> out;
    std::stringstream ss(s.substr(open + 1, close - open - 1));
    std::string tok;
    while (std::getline(ss, tok, ',')) {
      try {
        out.push_back(ParseQuantity(tok, models::Quantity::Dimensionless) * factor);
      } catch (const std::invalid_argument& e) {
        Fail(e.what());
      }
    }
    return out;
  }
  Fail("expected a list");
}

std::string ConfigNode::UnitWritten(const std::string& key) const {
  auto c = Optional(key);
  if (!c || !c->IsScalar()) return "";
  return UnitOf(c->Scalar());
}

static ValueLocation LocationOf(const YAML::Node& n, ValueLocation::Form form, bool flow) {
  ValueLocation loc;
  loc.form = form;
  const YAML::Mark m = n.Mark();
  loc.pos = m.pos;
  loc.line = m.line;
  loc.column = m.column;
  loc.flow = flow;
  return loc;
}

ValueLocation ConfigNode::ScalarLocation() const {
  ValueLocation loc = LocationOf(node_, ValueLocation::Form::Scalar, in_flow_);
  loc.scalar = Scalar();
  loc.unit = UnitOf(loc.scalar);
  return loc;
}

ValueLocation ConfigNode::ListItemLocation(size_t i) const {
  if (node_.IsSequence()) {
    const auto items = Items();
    if (i >= items.size()) Fail(fmt::format("no item {} in a list of {}", i, items.size()));
    ValueLocation loc = items[i].ScalarLocation();
    loc.form = ValueLocation::Form::ListItem;
    return loc;
  }
  if (node_.IsMap()) {
    const auto items = Child("values").Items();
    if (i >= items.size()) Fail(fmt::format("no item {} in a list of {}", i, items.size()));
    ValueLocation loc = LocationOf(items[i].yaml(), ValueLocation::Form::ValuesUnitMap, items[i].in_flow());
    loc.scalar = items[i].Scalar();
    loc.unit = String("unit", "");
    return loc;
  }
  const std::string s = Scalar();
  const auto close = s.find(']');
  if (close == std::string::npos) Fail("expected a list written as '[...] unit'");
  ValueLocation loc = LocationOf(node_, ValueLocation::Form::StringTable, in_flow_);
  loc.scalar = s;
  loc.item = static_cast<int>(i);
  std::string unit = s.substr(close + 1);
  while (!unit.empty() && std::isspace(static_cast<unsigned char>(unit.front()))) unit.erase(unit.begin());
  while (!unit.empty() && std::isspace(static_cast<unsigned char>(unit.back()))) unit.pop_back();
  loc.unit = unit;
  return loc;
}

ValueLocation ConfigNode::DefaultLocation(const std::string& key) const {
  if (!node_.IsMap()) Fail("expected a mapping");
  const bool flow = node_.Style() == YAML::EmitterStyle::Flow;
  // A block map's own mark may sit on an anchor or tag on the parent's line; its first key is
  // where a new line can go.
  ValueLocation loc = LocationOf(!flow && node_.begin() != node_.end() ? node_.begin()->first : node_,
                                 ValueLocation::Form::Default, flow);
  loc.key = key;
  return loc;
}

void ConfigNode::CheckKeys(const std::set<std::string>& allowed) const {
  if (!node_.IsMap()) Fail("expected a mapping");
  for (auto it = node_.begin(); it != node_.end(); ++it) {
    const std::string k = it->first.as<std::string>();
    if (!allowed.count(k)) {
      ConfigNode(it->first, file_, JoinPath(path_, k))
          .Fail(fmt::format("unknown key '{}' (allowed: {})", k, fmt::join(allowed, ", ")));
    }
  }
}

}  // namespace ttfit::models
