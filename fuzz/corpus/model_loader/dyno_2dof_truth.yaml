# Truth model of the synthetic dyno_2dof campaign (input to `ttfit synth`): a copy of
# configs/models/dyno_2dof.yaml (Table 2.1 experimental estimates). Hidden from the baseline:
# the as-built shaft stiffness (1295.7 vs the design 1195 Nm/rad), the as-built inertias and
# the shaft damping C12 = 0.18 Nm s/rad (no design value). No fitting command reads this file.
# Chapter 2 drivetrain dynamometer: drive motor J1 and absorbing motor J2 joined by the
# fabricated coupling shaft (dissertation Table 2.1, experimental estimates). fn ~ 22.2 Hz.
model: dyno_2dof
description: 2-DOF dynamometer shaft, Table 2.1 experimental column
nodes:
  J1: {inertia: 0.07 kg m^2}      # input (drive) motor with shafting and couplings
  J2: {inertia: 1.37 kg m^2}      # output (absorbing) motor
elements:
  shaft: {type: spring_damper, between: [J1, J2], stiffness: 1295.7 Nm/rad, damping: 0.18 Nm s/rad}
excitation: {node: J1}
sensors:
  T_shaft: {torque_of: shaft}
ttfrf: {output: T_shaft}          # shaft torque over the input torque (appendix output matrix C)
