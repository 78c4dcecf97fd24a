#include "models/units.hpp"

#include <fmt/core.h>
#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace ttfit::models {
namespace {

struct UnitEntry {
  const char* spelling;  // normalised: no spaces, '*' removed, "N.m" -> "Nm"
  Quantity quantity;
  double factor;         // SI = value * factor
};

// Spellings are normalised by Normalise() below before lookup.
const UnitEntry kUnits[] = {
    {"", Quantity::Dimensionless, 1.0},
    {"-", Quantity::Dimensionless, 1.0},
    {"%", Quantity::Dimensionless, 0.01},
    {"rad", Quantity::Angle, 1.0},
    {"deg", Quantity::Angle, kDegToRad},
    {"rad/s", Quantity::AngularSpeed, 1.0},
    {"rpm", Quantity::AngularSpeed, kRpmToRadPerS},
    {"Hz", Quantity::AngularSpeed, 2.0 * kPi},
    {"deg/s", Quantity::AngularSpeed, kDegToRad},
    {"Hz", Quantity::Frequency, 1.0},
    {"kHz", Quantity::Frequency, 1000.0},
    {"Nm", Quantity::Torque, 1.0},
    {"kNm", Quantity::Torque, 1000.0},
    {"kgm^2", Quantity::Inertia, 1.0},
    {"kgm2", Quantity::Inertia, 1.0},
    {"gcm^2", Quantity::Inertia, 1e-7},
    {"Nm/rad", Quantity::Stiffness, 1.0},
    {"Nm/deg", Quantity::Stiffness, 1.0 / kDegToRad},
    {"kNm/rad", Quantity::Stiffness, 1000.0},
    {"Nms/rad", Quantity::Damping, 1.0},
    {"Nm/(rad/s)", Quantity::Damping, 1.0},
    {"Nm/rpm", Quantity::Damping, 1.0 / kRpmToRadPerS},
    {"Nms/deg", Quantity::Damping, 1.0 / kDegToRad},
    {"s", Quantity::Time, 1.0},
    {"ms", Quantity::Time, 1e-3},
    {"kg", Quantity::Mass, 1.0},
    {"g", Quantity::Mass, 1e-3},
    {"m", Quantity::Length, 1.0},
    {"mm", Quantity::Length, 1e-3},
    {"cm", Quantity::Length, 1e-2},
    {"Nm/rad", Quantity::ControllerIntegral, 1.0},
    {"Nm/(rad)", Quantity::ControllerIntegral, 1.0},
    {"rpm/sqrt(Nm)", Quantity::CapacityFactor, kRpmToRadPerS},
    {"rpm/Nm^(1/2)", Quantity::CapacityFactor, kRpmToRadPerS},
    {"rpm/\u221aNm", Quantity::CapacityFactor, kRpmToRadPerS},
    {"rad/s/sqrt(Nm)", Quantity::CapacityFactor, 1.0},
    {"(rad/s)/sqrt(Nm)", Quantity::CapacityFactor, 1.0},
    {"m^2", Quantity::Area, 1.0},
    {"cm^2", Quantity::Area, 1e-4},
    {"mm^2", Quantity::Area, 1e-6},
    {"kg/m^3", Quantity::Density, 1.0},
    {"g/cm^3", Quantity::Density, 1e3},
    {"N", Quantity::Force, 1.0},
    {"kN", Quantity::Force, 1e3},
};

std::string Normalise(std::string_view unit) {
  std::string out;
  for (char c : unit) {
    if (c == ' ' || c == '*' || c == '\t' || c == '.' || c == '\xc2' || c == '\xb7') continue;
    out.push_back(c);
  }
  // "N m" variants all collapse to "Nm" by the removal of spaces and dots above.
  if (out == "Nms/rad" || out == "Nsm/rad") return "Nms/rad";
  return out;
}

bool SplitNumber(std::string_view text, double& value, std::string_view& unit) {
  size_t b = 0;
  while (b < text.size() && std::isspace(static_cast<unsigned char>(text[b]))) ++b;
  size_t e = text.size();
  while (e > b && std::isspace(static_cast<unsigned char>(text[e - 1]))) --e;
  text = text.substr(b, e - b);
  if (text.empty()) return false;
  const char* first = text.data();
  const char* last = text.data() + text.size();
  if (*first == '+') ++first;
  auto res = std::from_chars(first, last, value);
  if (res.ec == std::errc::result_out_of_range) {
    throw std::invalid_argument(fmt::format("'{}' is out of the range of a number", text));
  }
  if (res.ec != std::errc()) return false;
  unit = std::string_view(res.ptr, static_cast<size_t>(last - res.ptr));
  while (!unit.empty() && std::isspace(static_cast<unsigned char>(unit.front()))) unit.remove_prefix(1);
  return true;
}

}  // namespace

const char* QuantityName(Quantity q) {
  switch (q) {
    case Quantity::Dimensionless: return "dimensionless";
    case Quantity::Angle: return "angle";
    case Quantity::AngularSpeed: return "speed";
    case Quantity::Frequency: return "frequency";
    case Quantity::Torque: return "torque";
    case Quantity::Inertia: return "inertia";
    case Quantity::Stiffness: return "stiffness";
    case Quantity::Damping: return "damping";
    case Quantity::Time: return "time";
    case Quantity::Mass: return "mass";
    case Quantity::Length: return "length";
    case Quantity::ControllerIntegral: return "integral gain";
    case Quantity::CapacityFactor: return "capacity factor";
    case Quantity::Area: return "area";
    case Quantity::Density: return "density";
    case Quantity::Force: return "force";
  }
  return "?";
}

const char* SiUnit(Quantity q) {
  switch (q) {
    case Quantity::Dimensionless: return "";
    case Quantity::Angle: return "rad";
    case Quantity::AngularSpeed: return "rad/s";
    case Quantity::Frequency: return "Hz";
    case Quantity::Torque: return "Nm";
    case Quantity::Inertia: return "kg m^2";
    case Quantity::Stiffness: return "Nm/rad";
    case Quantity::Damping: return "Nm s/rad";
    case Quantity::Time: return "s";
    case Quantity::Mass: return "kg";
    case Quantity::Length: return "m";
    case Quantity::ControllerIntegral: return "Nm/rad";
    case Quantity::CapacityFactor: return "rad/s/sqrt(Nm)";
    case Quantity::Area: return "m^2";
    case Quantity::Density: return "kg/m^3";
    case Quantity::Force: return "N";
  }
  return "";
}

std::vector<std::string> AcceptedUnits(Quantity q) {
  std::vector<std::string> out;
  for (const auto& u : kUnits) {
    if (u.quantity == q && u.spelling[0] != '\0') out.emplace_back(u.spelling);
  }
  return out;
}

double UnitFactor(std::string_view unit, Quantity q) {
  const std::string n = Normalise(unit);
  for (const auto& u : kUnits) {
    if (u.quantity == q && n == u.spelling) return u.factor;
  }
  if (n.empty()) return 1.0;
  throw std::invalid_argument(fmt::format("unknown unit '{}' for a {} (accepted: {})", unit,
                                          QuantityName(q), fmt::join(AcceptedUnits(q), ", ")));
}

QuantityRange AcceptedRange(Quantity q) {
  const double tiny = std::numeric_limits<double>::min();  // below: subnormal, an underflow
  switch (q) {
    case Quantity::Dimensionless: return {tiny, 1e12};
    case Quantity::Angle: return {tiny, 1e6};             // rad
    case Quantity::AngularSpeed: return {tiny, 1e5};      // rad/s (~955 000 rpm)
    case Quantity::Frequency: return {tiny, 1e6};         // Hz
    case Quantity::Torque: return {tiny, 1e7};            // Nm
    case Quantity::Inertia: return {1e-9, 1e4};           // kg m^2
    case Quantity::Stiffness: return {tiny, 1e9};         // Nm/rad
    case Quantity::Damping: return {tiny, 1e7};           // Nm s/rad
    case Quantity::Time: return {tiny, 1e7};              // s
    case Quantity::Mass: return {1e-9, 1e6};              // kg
    case Quantity::Length: return {1e-9, 1e3};            // m
    case Quantity::ControllerIntegral: return {tiny, 1e12};  // Nm/rad
    case Quantity::CapacityFactor: return {1e-3, 1e5};       // rad/s/sqrt(Nm) (~0.01 to 1e6 rpm/sqrt(Nm))
    case Quantity::Area: return {1e-12, 1e3};                // m^2
    case Quantity::Density: return {1e-3, 1e5};              // kg/m^3
    case Quantity::Force: return {tiny, 1e8};                // N
  }
  return {tiny, 1e12};
}

double ParseQuantity(std::string_view text, Quantity q) {
  double value = 0;
  std::string_view unit;
  {
    std::string_view t = text;
    while (!t.empty() && std::isspace(static_cast<unsigned char>(t.front()))) t.remove_prefix(1);
    if (!t.empty() && (t.front() == '+' || t.front() == '-')) t.remove_prefix(1);
    if (t.size() > 1 && t[0] == '0' && (t[1] == 'x' || t[1] == 'X')) {
      throw std::invalid_argument(fmt::format("'{}' is a hexadecimal number (write it in decimal)", text));
    }
  }
  if (!SplitNumber(text, value, unit)) {
    throw std::invalid_argument(fmt::format("'{}' is not a number with a unit", text));
  }
  if (!std::isfinite(value)) throw std::invalid_argument(fmt::format("'{}' is not finite", text));
  const double si = value * UnitFactor(unit, q);
  const QuantityRange r = AcceptedRange(q);
  const double mag = std::abs(si);
  if (!std::isfinite(si) || (mag != 0 && (mag < r.min_abs || mag > r.max_abs))) {
    const std::string si_unit = SiUnit(q)[0] ? std::string(" ") + SiUnit(q) : std::string();
    const std::string range = r.min_abs == std::numeric_limits<double>::min()
                                  ? fmt::format("magnitude at most {:g}{}", r.max_abs, si_unit)
                                  : fmt::format("magnitude {:g} to {:g}{}", r.min_abs, r.max_abs, si_unit);
    throw std::invalid_argument(fmt::format("'{}' is outside the accepted {} range ({})", text, QuantityName(q), range));
  }
  return si;
}

std::string UnitOf(std::string_view text) {
  double value = 0;
  std::string_view unit;
  if (!SplitNumber(text, value, unit)) return "";
  return std::string(unit);
}

double FromSi(double si, std::string_view unit, Quantity q) {
  return si / UnitFactor(unit, q);
}

}  // namespace ttfit::models
