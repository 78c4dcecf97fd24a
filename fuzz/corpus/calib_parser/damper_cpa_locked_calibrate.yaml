# Calibration of the nominal (baseline) model of the locked damper with CPA against the shipped
# virtual-test campaign (datasets/damper_cpa_locked.h5, 1200/1500/1800/2000 rpm, 30 Nm).
#   ttfit fit configs/campaigns/damper_cpa_locked/calibrate.yaml --out out/damper_cpa_locked
# Free: both spring stiffnesses (arc spring with the Table 3.9 tolerance 43 +- 2.5 Nm/deg as a
# prior), the straight spring's viscous damping and friction (Table 3.9 tuned them: 0.04
# Nm/rpm, 2 Nm), the CPA's tuning order (the design says 2, the test shows 1.93-1.96, Table 3.7)
# and its viscous damping. The band holds the damper mode (~12.5 Hz) and the CPA
# anti-resonance at order ~1.93 (38-65 Hz); the anti-resonance order term pairs the valley of
# model and test at every speed. The baseline has no speed-dependent stiffening and a constant
# CPA damping: the residual pattern across speeds is what `diagnose` is to read.
description: damper_cpa_locked, baseline model, linear (describing-function) fit 3-80 Hz
model: baseline.yaml
dataset: ../../../datasets/damper_cpa_locked.h5
plan: plan.yaml
points: all
bands: [3, 80]
parameters:
  - {path: arc_spring.stiffness, initial: 43 Nm/deg, lower: 20 Nm/deg, upper: 120 Nm/deg, prior: "43 ± 2.5 Nm/deg"}
  - {path: straight_spring.stiffness, initial: 55 Nm/deg, lower: 20 Nm/deg, upper: 120 Nm/deg}
  - {path: straight_damping.damping, lower: 0 Nm/rpm, upper: 1 Nm/rpm}
  - {path: straight_fric.torque, lower: 0 Nm, upper: 40 Nm}
  - {path: cpa.order, initial: 2, lower: 1.8, upper: 2.1}
  - {path: cpa.damping, initial: 0.002 Nm s/rad, lower: 1e-5 Nm s/rad, upper: 0.05 Nm s/rad, scale: log}
objective:
  magnitude_db: 1
  fn: 1000
  zeta: 100
  antiresonance_order: 1000
  mode_band: [6, 20]
  antiresonance_band: [30, 75]
mode: linear
solver: {multistart: 2, seed: 1, threads: 2}
targets: {fn_pct: 10, zeta_pct: 20}
