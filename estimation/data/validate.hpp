// Internal: the validation rules of the ttfit-dataset (docs/dataset_format.md) with pluggable
// "where" strings, so the same rules name HDF5 paths (0-based indices) or CSV lines (1-based).
#pragma once

#include "estimation/data/dataset.hpp"

#include <cstddef>
#include <string>
#include <string_view>

namespace ttfit::data::detail {

class Locator {
 public:
  virtual ~Locator() = default;
  // The point as a whole: "/points/<id>".
  virtual std::string Point(std::size_t p, const MeasuredPoint& point) const;
  // An operating-point attribute: "/points/<id> attribute clutch".
  virtual std::string Attr(std::size_t p, const MeasuredPoint& point, std::string_view name) const;
  // A whole per-frequency array: "/points/<id>/ttfrf".
  virtual std::string Field(std::size_t p, const MeasuredPoint& point, std::string_view name) const;
  // One element of a per-frequency array: "/points/<id>/ttfrf[12]" (0-based).
  virtual std::string Element(std::size_t p, const MeasuredPoint& point, std::string_view name,
                              std::size_t i) const;
};

// Throws DataError "<source>: <where>: <what>" at the first broken rule.
void Validate(const Dataset& dataset, const std::string& source, const Locator& where);

// "<source>: <where>: <what>" as a DataError.
[[noreturn]] void Fail(const std::string& source, const std::string& where, const std::string& what);

// A record number as the files store it (float64): a whole number >= 1 that fits an int.
// Throws DataError "<source>: <where>: value 1.5 must be a whole number >= 1 (a 1-based record
// number)" otherwise (also for 0, negatives, NaN, inf).
int RecordNumber(const std::string& source, const std::string& where, double v);

// Shortest round-trip text of a double ("0.1", "-0.3", "nan", "inf").
std::string Num(double v);

// Lower-cased extension including the dot (".h5"), "" if none.
std::string Extension(const std::string& path);

}  // namespace ttfit::data::detail
