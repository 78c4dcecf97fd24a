# Calibration of the tri-tone campaign with a model that contains the rig's effect classes
# (model_effects.yaml: ATF damping across the damper, friction knots at the test speeds),
# linear (describing-function) fit only. `plan:` gives the evaluator the records: the three
# tones of each record are linearised together (multiple-input describing function), as the
# rig played them; without it each tone would be taken as played alone and the friction knots
# would come out far off.
#   ttfit fit configs/campaigns/tritone_td_locked/calibrate_effects.yaml --out out/tritone_effects
description: tritone_td_locked, model with ATF damping and per-speed friction, linear multi-tone fit 3-16 Hz
model: model_effects.yaml
dataset: ../../../datasets/tritone_td_locked.h5
plan: plan.yaml
points: all
bands: [3, 16]
parameters:
  - {path: damper.stiffness, initial: 15 Nm/deg, lower: 8 Nm/deg, upper: 25 Nm/deg, prior: "15 ± 2 Nm/deg"}
  - {path: atf_damping.damping, lower: 0 Nm/rpm, upper: 0.5 Nm/rpm}
tables:
  - {path: damper_fric.torque, lower: 0 Nm, upper: 20 Nm}
objective:
  magnitude_db: 1
  fn: 1000
  zeta: 100
  mode_band: [5, 16]
mode: linear
solver: {multistart: 3, seed: 1, threads: 2}
targets: {fn_pct: 1, zeta_pct: 5}
