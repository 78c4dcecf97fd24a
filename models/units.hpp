// Physical quantities written with units in model and config files ("17 Nm/deg", "1500 rpm").
// Everything inside ttfit is SI: rad, rad/s, N m, kg m^2, N m/rad, N m s/rad, s, Hz.
#pragma once

#include <string>
#include <string_view>
#include <vector>

namespace ttfit::models {

enum class Quantity {
  Dimensionless,
  Angle,              // rad
  AngularSpeed,       // rad/s (speeds and angular frequencies; "Hz" means 2*pi rad/s)
  Frequency,          // Hz
  Torque,             // N m
  Inertia,            // kg m^2
  Stiffness,          // N m/rad
  Damping,            // N m s/rad
  Time,               // s
  Mass,               // kg
  Length,             // m
  ControllerIntegral, // N m/rad (integral gain of a speed controller: torque per rad of error)
  CapacityFactor,     // rad/s per sqrt(N m) (torque converter K = w_p / sqrt(tau_p); quoted in rpm/sqrt(Nm))
  Area,               // m^2
  Density,            // kg/m^3
  Force,              // N (a clutch's normal force)
};

const char* QuantityName(Quantity q);
// The SI unit string of a quantity ("Nm/rad").
const char* SiUnit(Quantity q);

// Parses "<number> [unit]" into SI. A bare number is SI. Throws std::invalid_argument with a
// message naming the text and the accepted units when the unit is unknown or of the wrong kind,
// and when the number is not a finite decimal (nan, inf, hex, overflow) or its SI value lies
// outside the quantity's AcceptedRange.
double ParseQuantity(std::string_view text, Quantity q);

// The physically sane magnitudes of a quantity in SI (docs/model_format.md, "Ranges"): a value
// is accepted when it is 0 or min_abs <= |v| <= max_abs. Signs are checked by the loaders.
struct QuantityRange {
  double min_abs;
  double max_abs;
};
QuantityRange AcceptedRange(Quantity q);

// The unit written in `text` (normalised spelling), or "" for a bare number.
std::string UnitOf(std::string_view text);

// Factor that converts a value in `unit` to SI for quantity q (throws if not accepted).
double UnitFactor(std::string_view unit, Quantity q);

// Converts an SI value to `unit` (e.g. for reports in Nm/deg).
double FromSi(double si, std::string_view unit, Quantity q);

// The units accepted for q, for error messages and documentation.
std::vector<std::string> AcceptedUnits(Quantity q);

constexpr double kPi = 3.14159265358979323846;
constexpr double kRpmToRadPerS = 2.0 * kPi / 60.0;
constexpr double kDegToRad = kPi / 180.0;

}  // namespace ttfit::models
