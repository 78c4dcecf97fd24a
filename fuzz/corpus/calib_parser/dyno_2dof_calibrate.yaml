# Calibration of the design model of the chapter-2 dynamometer (baseline.yaml, Table 2.1 design
# column) against the shipped sine-dwell campaign (datasets/dyno_2dof.h5, 1-50 Hz at 1 Hz).
#   ttfit fit configs/campaigns/dyno_2dof/calibrate.yaml --out out/dyno_2dof
# Identifiability: the shaft-torque TTFRF of a free-free 2-DOF system is
#   H = r (K + jwC) / (K + jwC - w^2 Jr),   Jr = J1 J2 / (J1 + J2),   r = J2 / (J1 + J2),
# so one TTFRF determines only K/Jr (the 22 Hz shaft mode), C/Jr (its damping) and r (the
# low-frequency level, 0.95: a 5 % change of J1 moves it by 0.02 dB). J1, J2, K12 and C12 are
# known only up to a common scale, so one inertia must be fixed: J2 (the absorbing motor,
# 95 % of the total inertia) is held at its design value 1.34 kg m^2 and sets the scale; J1,
# K12 and C12 are fitted. K12 and C12 are then as accurate as J2 is: the dissertation updated
# both inertias from the shafting and couplings before fitting the stiffness (section 2.3), and
# with J2 held at the design value K12 comes out low by J2_design/J2_as-built (about 2 %).
# No dissertation tolerance exists for these values, so no priors.
description: dyno_2dof, design model, linear fit 2-50 Hz (J2 held at design to set the scale)
model: baseline.yaml
dataset: ../../../datasets/dyno_2dof.h5
plan: plan.yaml
points: all
bands: [2, 50]
parameters:
  - {path: shaft.stiffness, lower: 600 Nm/rad, upper: 2500 Nm/rad}
  - {path: shaft.damping, lower: 0.01 Nm s/rad, upper: 2 Nm s/rad, scale: log}
  - {path: J1.inertia, lower: 0.03 kg m^2, upper: 0.15 kg m^2}
objective:
  magnitude_db: 1
  mode_band: [10, 40]
mode: linear
solver: {multistart: 3, seed: 1, threads: 2}
targets: {fn_pct: 1, zeta_pct: 5}
