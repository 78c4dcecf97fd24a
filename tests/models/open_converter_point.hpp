// The operating point of the open-converter tests: the output speed the dyno holds, 75 Nm mean
// torque at the pump and 20 Nm dynamic (dissertation Table 4.1).
#pragma once

#include "models/assembly.hpp"
#include "models/units.hpp"

namespace ttfit::models::testing {

inline OperatingPoint OpenConverterPoint(double output_rpm) {
  OperatingPoint op;
  op.speed_rad_s = output_rpm * kRpmToRadPerS;
  op.mean_torque_Nm = 75;
  op.amplitude_Nm = 20;
  return op;
}

}  // namespace ttfit::models::testing
