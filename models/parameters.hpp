// Parameter values of a model, kept apart from the network's structure (as a Drake context
// is), so an estimator can read and set any of them by path without rebuilding the network.
#pragma once

#include "models/units.hpp"

#include <optional>
#include <string>
#include <vector>

namespace ttfit::models {

struct ParameterInfo {
  std::string path;          // "damper.stiffness", "damper_fric.torque[2]", "hub.inertia"
  Quantity quantity = Quantity::Dimensionless;
  std::string user_unit;     // the unit the model file wrote ("Nm/deg"), "" = SI
  std::string source;        // "file.yaml:12" where it was defined
  bool positive = false;     // must be > 0 (inertia, stiffness, ...)
  bool non_negative = false; // must be >= 0 (damping, friction, ...)
  std::optional<double> table_x;   // for a table knot: its abscissa (SI), e.g. speed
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
