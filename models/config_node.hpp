// A YAML node that knows where it came from, so every error names file:line and key path.
#pragma once

#include "models/units.hpp"

#include <yaml-cpp/yaml.h>

#include <optional>
#include <set>
#include <string>
#include <vector>

namespace ttfit::models {

class ConfigNode {
 public:
  ConfigNode(YAML::Node node, std::string file, std::string path)
      : node_(std::move(node)), file_(std::move(file)), path_(std::move(path)) {}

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

  // Throws if the map has keys outside `allowed`.
  void CheckKeys(const std::set<std::string>& allowed) const;

  // "file:line: path: message" (the one-line format of every model error).
  [[noreturn]] void Fail(const std::string& message) const;
  std::string Where() const;  // "file:line: path"

 private:
  YAML::Node node_;
  std::string file_;
  std::string path_;
};

}  // namespace ttfit::models
