# Calibration of the locked one-stage turbine damper with a model that contains the rig's effect
# classes (model_effects.yaml: ATF damping across the damper, friction knots at the test
# speeds) against the shipped virtual-test campaign. Issue goal at every speed: fn error < 1 %,
# zeta error < 5 %, friction knots within 10 % (tests/estimation/calibration, scenario test).
# The damper loss factor is held at the baseline's 0.22: structural_damper acts as the viscous
# damping eta K / (2 pi f_ref) (f_ref = 70 Hz), the same class as atf_damping, so the two are
# exactly correlated (r = -1.000 when both are free) and only their sum is identifiable.
#   ttfit fit configs/campaigns/one_stage_td_locked/calibrate_effects.yaml --out out/one_stage_td_effects
# (linear fit in ~0.3 s, then the time-domain polish below in ~15-30 s)
description: one_stage_td_locked, model with ATF damping and per-speed friction, linear fit 3-16 Hz
model: model_effects.yaml
dataset: ../../../datasets/one_stage_td_locked.h5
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
# Then the virtual test of the dataset's own plan (36 single-tone records of 13 s per point),
# from the linear optimum, by surrogate steps (the describing-function model corrected by the
# virtual test): removes the describing function's bias where friction dominates (2000 rpm
# knot -1.9 % -> -0.02 %); 3 steps, 20 virtual tests (LM with jacobian: linear: the same
# optimum in 24; bench_fit_benchmark times both).
polish: {mode: time, jacobian: linear, method: surrogate}
targets: {fn_pct: 1, zeta_pct: 5}
