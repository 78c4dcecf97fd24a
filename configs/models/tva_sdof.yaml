# Classical tuned vibration absorber on an undamped single-DOF primary (Den Hartog, Mechanical
# Vibrations, 1956): primary inertia J1 on a spring to ground, absorber inertia J2 (mass ratio
# mu = J2/J1 = 0.05) on a spring-damper from J1. The TTFRF is the primary spring's torque over
# the excitation torque, i.e. the primary's dynamic magnification X1 k1 / T. Primary frequency
# sqrt(k1/J1) = 100 rad/s (15.92 Hz). The absorber's values are a mistuned start for
# configs/tune/tva_den_hartog.yaml.
model: tva_sdof
description: undamped single-DOF primary with a classical TVA (mu = 0.05)
nodes:
  J1: {inertia: 1 kg m^2}       # primary
  J2: {inertia: 0.05 kg m^2}    # absorber
elements:
  primary:  {type: spring, between: [J1, ground], stiffness: 10000 Nm/rad}
  absorber: {type: spring_damper, between: [J1, J2], stiffness: 400 Nm/rad, damping: 2 Nm s/rad}
excitation: {node: J1}
sensors:
  T_primary: {torque_of: primary}
ttfrf: {output: T_primary}
