# ttfit synth truth sidecar: NOT read by any fitting command
format: ttfit-truth
version: 1
dataset: ptva_sun.h5
model: ptva_sun
truth_file: configs/campaigns/ptva_sun/truth.yaml
plan_file: configs/campaigns/ptva_sun/plan.yaml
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
  - {path: J3.inertia, si: 0.002073, si_unit: kg m^2, value: 0.002073, unit: kg m^2}
  - {path: J4.inertia, si: 0.008476, si_unit: kg m^2, value: 0.008476, unit: kg m^2}
  - {path: shaft.stiffness, si: 1295.7, si_unit: Nm/rad, value: 1295.7, unit: Nm/rad}
  - {path: shaft.damping, si: 0.48, si_unit: Nm s/rad, value: 0.48, unit: Nm s/rad}
  - {path: gears.sun_teeth, si: 39, si_unit: ""}
  - {path: gears.ring_teeth, si: 81, si_unit: ""}
  - {path: rubber.stiffness, si: 47.39, si_unit: Nm/rad, value: 47.39, unit: Nm/rad}
  - {path: rubber.damping, si: 0.2, si_unit: Nm s/rad, value: 0.2, unit: Nm s/rad}
truth_text: |
  # Truth model of the synthetic ptva_sun campaign (input to `ttfit synth`): a copy of
  # configs/models/ptva_sun.yaml (Table 2.2 model on the Table 2.1 experimental dyno). Hidden from the
  # baseline: the as-built shaft stiffness (1295.7 vs the design 1195 Nm/rad) and the as-built
  # dyno inertias (J1 0.07 incl. carrier and planets, J2 1.37 kg m^2). No fitting command reads
  # this file.
  # Sun pTVA (dissertation section 2.4, Table 2.2): the planetary carrier (with planets, lumped
  # into J1 = 0.07 kg m^2) on the drive side of the shaft, ring gear grounded, absorber J4 on a
  # rubber spring-damper from the free sun gear J3. G = S/(S+R) = 39/120 = 0.325.
  model: ptva_sun
  description: 2-DOF dyno with the sun pTVA (ring grounded), Table 2.2
  nodes:
    J1: {inertia: 0.07 kg m^2}        # drive motor + carrier and planets
    J2: {inertia: 1.37 kg m^2}        # absorbing motor
    J3: {inertia: 0.002073 kg m^2}    # sun gear
    J4: {inertia: 0.008476 kg m^2}    # absorber (shaft collar)
  elements:
    shaft:  {type: spring_damper, between: [J1, J2], stiffness: 1295.7 Nm/rad, damping: 0.480 Nm s/rad}
    gears:  {type: planetary, sun: J3, ring: ground, carrier: J1, sun_teeth: 39, ring_teeth: 81}
    rubber: {type: spring_damper, between: [J3, J4], stiffness: 47.39 Nm/rad, damping: 0.2 Nm s/rad}
  excitation: {node: J1}
  sensors:
    T_shaft: {torque_of: shaft}
  ttfrf: {output: T_shaft}

