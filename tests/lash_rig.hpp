// The lash test rig shared by the lash's unit tests and its virtual-test comparisons:
//   T_m + T sin(wt) -> [J1] --lash (500 Nm/rad, 0.5 Nm s/rad, 2 deg)-- [J2] --5000 Nm/rad-- dyno (held)
// With the dyno held its engaged mode is at 15.11 Hz (J1, J2 = 0.05 kg m^2).
#pragma once

namespace ttfit::testing {

inline constexpr const char* kLashRig =
    "model: lash_rig\n"
    "nodes:\n"
    "  J1: {inertia: 0.05 kg m^2}\n"
    "  J2: {inertia: 0.05 kg m^2}\n"
    "  dyno: {inertia: 1 kg m^2}\n"
    "elements:\n"
    "  gap: {type: lash, between: [J1, J2], stiffness: 500 Nm/rad, damping: 0.5 Nm s/rad, backlash: 2 deg}\n"
    "  shaft: {type: spring, between: [J2, dyno], stiffness: 5000 Nm/rad}\n"
    "  hold: {type: speed_source, node: dyno}\n"
    "excitation: {node: J1}\n"
    "operating: {speed_node: dyno}\n"
    "sensors:\n"
    "  T_out: {torque_of: shaft}\n"
    "ttfrf: {output: T_out}\n";

}  // namespace ttfit::testing
