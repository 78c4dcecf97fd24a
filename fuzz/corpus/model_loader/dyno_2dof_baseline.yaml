# dyno_2dof baseline: the model an engineer starts from, Table 2.1 design column
# (K12 1195 Nm/rad, J1 0.067, J2 1.34 kg m^2). C12 has no design value: 0.1 Nm s/rad is a
# lightly-damped starting guess (steel shaft), to be fitted.
# Chapter 2 drivetrain dynamometer: drive motor J1 and absorbing motor J2 joined by the
# fabricated coupling shaft (dissertation Table 2.1, design values). fn ~ 21.8 Hz.
model: dyno_2dof
description: 2-DOF dynamometer shaft, Table 2.1 design column
nodes:
  J1: {inertia: 0.067 kg m^2}      # input (drive) motor with shafting and couplings
  J2: {inertia: 1.34 kg m^2}      # output (absorbing) motor
elements:
  shaft: {type: spring_damper, between: [J1, J2], stiffness: 1195 Nm/rad, damping: 0.1 Nm s/rad}
excitation: {node: J1}
sensors:
  T_shaft: {torque_of: shaft}
ttfrf: {output: T_shaft}          # shaft torque over the input torque (appendix output matrix C)
