// Parameter values of a model, kept apart from the network's structure (as a Drake context
// is), so an estimator can read and set any of them by path without rebuilding the network.
#pragma once

#include "models/units.hpp"

#include <optional>
#include <string>
#include <vector>

namespace ttfit::models {

// Where a parameter's value is written in the model file's text, recorded while the model loads
// so that a fitted model can be written by splicing new values into the original text
// (models/model_writer.hpp). pos/line/column are yaml-cpp's Mark() of the YAML node named below:
// 0-based, pos in bytes from the start of the YAML stream (after a UTF-8 byte-order mark, which
// yaml-cpp skips).
struct ValueLocation {
  enum class Form {
    Derived,        // computed by the element's factory from other values; not in the file
    Default,        // not in the file: the element's default; the node is the map that would
                    // hold `key` (the element's spec, a tone's map): a flow map's '{' (or its
                    // anchor/tag), a block map's first key
    Scalar,         // one scalar with its own unit ("17 Nm/deg", a bare number = SI); node: it
    ListItem,       // one item of a list of quantities ([2 Nm, 3 Nm]); node: the item scalar
    StringTable,    // item `item` of a whole list written as one string ("[0, 1000, 2000] rpm");
                    // node: that string; the items are bare numbers in `unit`
    ValuesUnitMap,  // item of {values: [...], unit: Nm}; node: the item, a bare number in `unit`
    Inherited,      // written in a variant's base file (docs/model_format.md "Variants"), not in the
                    // variant: a new value goes into the variant's `set:` map as `key: value unit`
                    // (key = the parameter's path, unit = ParameterInfo::user_unit); node: that map
                    // (`flow` as for Default), pos -1 when the variant has none yet
  };
  Form form = Form::Derived;
  long pos = -1;
  int line = -1, column = -1;
  int item = -1;          // StringTable: index of the item inside the string
  std::string unit;       // the unit the written number is in ("" = SI)
  std::string key;        // Default: the key that would hold the value
  std::string scalar;     // the node's scalar as loaded (the whole string of a StringTable), to
                          // check the text at pos before writing
  bool flow = false;      // the node sits in a flow collection ([...] or {...}); Default: the map
                          // itself is a flow map
};

const char* FormName(ValueLocation::Form form);

struct ParameterInfo {
  std::string path;          // "damper.stiffness", "damper_fric.torque[2]", "hub.inertia"
  Quantity quantity = Quantity::Dimensionless;
  std::string user_unit;     // the unit the model file wrote ("Nm/deg"), "" = SI
  std::string source;        // "file.yaml:12" where it was defined
  bool positive = false;     // must be > 0 (inertia, stiffness, ...)
  bool non_negative = false; // must be >= 0 (damping, friction, ...)
  // For a knot of a table against mean speed: its speed (rad/s); the calibration's `tables`
  // (smoothness, fixed knots, knot_rpm) work on these. Knots of tables against another
  // abscissa (a torque converter's speed ratio) are plain parameters "<name>.<key>[i]".
  std::optional<double> table_x;
  ValueLocation location;    // where the value is written in the model file's text
};

// Flat vector of SI values plus their descriptions. Indices are stable for the life of the
// network that created them.
class ParameterSet {
 public:
  int Add(ParameterInfo info, double value_si);

  int size() const { return static_cast<int>(values_.size()); }
  const std::vector<double>& values() const { return values_; }
  std::vector<double>& mutable_values() { return values_; }
  double operator[](int i) const { return values_[static_cast<size_t>(i)]; }
  const ParameterInfo& info(int i) const { return infos_[static_cast<size_t>(i)]; }
  // For the loader only (a variant re-homes its base's values).
  ParameterInfo& mutable_info(int i) { return infos_[static_cast<size_t>(i)]; }

  // Index of a path, or nullopt.
  std::optional<int> Find(const std::string& path) const;
  // Index of a path; throws std::invalid_argument naming the path (and close matches).
  int Index(const std::string& path) const;
  // All indices whose path starts with "<prefix>[" (the knots of a table parameter).
  std::vector<int> TableKnots(const std::string& prefix) const;

  double Get(const std::string& path) const { return values_[static_cast<size_t>(Index(path))]; }
  // Sets a value (SI), checking the sign rules of the parameter.
  void Set(const std::string& path, double value_si);
  void SetByIndex(int i, double value_si);

  // Checks every value against its sign rules; throws std::invalid_argument naming the first
  // offender.
  void Validate() const;

 private:
  std::vector<double> values_;
  std::vector<ParameterInfo> infos_;
};

}  // namespace ttfit::models
