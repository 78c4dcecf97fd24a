// A YAML node that knows where it came from, so every error names file:line and key path.
#pragma once

#include "models/parameters.hpp"
#include "models/units.hpp"

#include <yaml-cpp/yaml.h>

#include <optional>
#include <set>
#include <string>
#include <vector>

namespace ttfit::models {

class ConfigNode {
 public:
  // in_flow: the node is an entry or item of a flow collection ([...] or {...}).
  ConfigNode(YAML::Node node, std::string file, std::string path, bool in_flow = false)
      : node_(std::move(node)), file_(std::move(file)), path_(std::move(path)), in_flow_(in_flow) {}

  // Loads a YAML file; parse errors name file:line.
  static ConfigNode LoadFile(const std::string& file);
  static ConfigNode LoadString(const std::string& text, const std::string& source_name);

  const YAML::Node& yaml() const { return node_; }
  const std::string& file() const { return file_; }
  const std::string& path() const { return path_; }
  int line() const;  // 1-based, 0 if unknown

  bool IsMap() const { return node_.IsMap(); }
  bool IsSequence() const { return node_.IsSequence(); }
  bool IsScalar() const { return node_.IsScalar(); }
  bool Has(const std::string& key) const;

  ConfigNode Child(const std::string& key) const;          // required; error if missing
  std::optional<ConfigNode> Optional(const std::string& key) const;
  std::vector<std::pair<std::string, ConfigNode>> Entries() const;  // a map's entries in order
  std::vector<ConfigNode> Items() const;                    // a sequence's items

  std::string Scalar() const;                               // this node as a string
  std::string String(const std::string& key) const;
  std::string String(const std::string& key, const std::string& fallback) const;
  double Number(const std::string& key) const;              // plain number
  double Quantity(const std::string& key, models::Quantity q) const;  // "17 Nm/deg" -> SI
  double Quantity(const std::string& key, models::Quantity q, double fallback_si) const;
  double AsQuantity(models::Quantity q) const;              // this scalar as a quantity
  // A list of quantities: either [1, 2, 3] with a unit per item, or "[0, 1000] rpm" style
  // `{values: [...], unit: rpm}`; each item may carry its own unit.
  std::vector<double> QuantityList(models::Quantity q) const;
  // The unit written (for reports), "" for a bare number.
  std::string UnitWritten(const std::string& key) const;

  // Where a value sits in the text (models::ValueLocation), read-only:
  //   ScalarLocation      this scalar, a quantity with its own unit;
  //   ListItemLocation    item i of this list of quantities, whichever QuantityList form;
  //   DefaultLocation     this map, as the place where `key` (absent) would be written.
  ValueLocation ScalarLocation() const;
  ValueLocation ListItemLocation(size_t i) const;
  ValueLocation DefaultLocation(const std::string& key) const;
  bool in_flow() const { return in_flow_; }

  // Throws if the map has keys outside `allowed`.
  void CheckKeys(const std::set<std::string>& allowed) const;

  // "file:line: path: message" (the one-line format of every model error).
  [[noreturn]] void Fail(const std::string& message) const;
  std::string Where() const;  // "file:line: path"

 private:
  YAML::Node node_;
  std::string file_;
  std::string path_;
  bool in_flow_ = false;
  bool ChildrenInFlow() const { return in_flow_ || node_.Style() == YAML::EmitterStyle::Flow; }
};

}  // namespace ttfit::models
