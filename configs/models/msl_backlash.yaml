# Modelica.Mechanics.Rotational.Examples.Backlash (MSL 4.0), the reference tests/reference/msl/Backlash.csv.
# Two free oscillators released from pi/2 rad: inertia1 on a spring-damper to ground, inertia2
# on an elasto-backlash to ground. `between: [flange_b, flange_a]` as in msl_first.yaml: the
# Modelica elements have flange_a on the fixed housing and flange_b on the inertia, so
# phi_rel = inertia angle - 0 (starts at +pi/2, as in the reference).
model: msl_backlash
description: Modelica.Mechanics.Rotational.Examples.Backlash - spring-damper vs elasto-backlash oscillator
nodes:
  inertia1: {inertia: 5 kg m^2, angle: 1.5707963267948966 rad, speed: 0 rad/s}
  inertia2: {inertia: 5 kg m^2, angle: 1.5707963267948966 rad, speed: 0 rad/s}
elements:
  springDamper:   {type: spring_damper, between: [inertia1, ground], stiffness: 2e4 Nm/rad, damping: 50 Nm s/rad}
  elastoBacklash: {type: lash, between: [inertia2, ground], stiffness: 2e4 Nm/rad, damping: 50 Nm s/rad, backlash: 0.7853981633974483 rad}
sensors:
  T_springDamper: {torque_of: springDamper}
  T_elastoBacklash: {torque_of: elastoBacklash}
