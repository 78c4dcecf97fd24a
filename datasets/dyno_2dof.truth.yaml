# ttfit synth truth sidecar: NOT read by any fitting command
format: ttfit-truth
version: 1
dataset: dyno_2dof.h5
model: dyno_2dof
truth_file: configs/campaigns/dyno_2dof/truth.yaml
plan_file: configs/campaigns/dyno_2dof/plan.yaml
synth:
  seed: 1
  snr_dB: 40
  noise: white Gaussian on T_in, T_out, S_in, S_out; sigma = dynamic RMS / 10^(snr_dB/20) per channel and record
  imbalance_Nm: 0.5
  imbalance: first order (output speed / 60 Hz) on T_out, random phase per record
hidden_effects:
  []
parameters:
  - {path: J1.inertia, si: 0.07, si_unit: kg m^2, value: 0.07, unit: kg m^2}
  - {path: J2.inertia, si: 1.37, si_unit: kg m^2, value: 1.37, unit: kg m^2}
  - {path: shaft.stiffness, si: 1295.7, si_unit: Nm/rad, value: 1295.7, unit: Nm/rad}
  - {path: shaft.damping, si: 0.18, si_unit: Nm s/rad, value: 0.18, unit: Nm s/rad}
truth_text: |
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

