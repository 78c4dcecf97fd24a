# Calibration of the nominal (baseline) model of the locked one-stage conventional damper
# against the shipped virtual-test campaign (datasets/one_stage_cd_locked.h5, 750/1200/1500/
# 2000 rpm, 40 Nm): the dissertation's unsolved case (Table 3.8: the test's fn rises 4.75 ->
# 7.19 Hz with speed, the model's did not).
#   ttfit fit configs/campaigns/one_stage_cd_locked/calibrate.yaml --out out/one_stage_cd_locked
# Free: the stiffness (nominal 3 Nm/deg; the dissertation tuned 4.5), the viscous damping
# (Table 3.9 tuned 0.2 Nm/rpm; not a design value) and the friction table. The baseline has
# no stiffening with speed, so one stiffness cannot follow the rising fn: expect fn errors that
# grow with speed; the modal_errors.csv pass/fail column shows where the model class fails.
# The friction knots at 0/1000/2000/3000 rpm: the 3000 rpm knot has no test point between its
# neighbours and is held (fixed_knots).
description: one_stage_cd_locked, baseline model, linear (describing-function) fit 1.5-12 Hz
model: baseline.yaml
dataset: ../../../datasets/one_stage_cd_locked.h5
plan: plan.yaml
points: all
bands: [1.5, 12]
parameters:
  - {path: damper.stiffness, initial: 3 Nm/deg, lower: 1 Nm/deg, upper: 15 Nm/deg}
  - {path: damper_damping.damping, lower: 0 Nm/rpm, upper: 2 Nm/rpm}
tables:
  - {path: damper_fric.torque, lower: 0 Nm, upper: 80 Nm, fixed_knots: [3000 rpm]}
# Magnitude only: the heavily damped 1500 rpm point (test zeta ~0.48) has no peak that the
# modal fn/zeta terms can pair point to point; fn and zeta are still reported per speed.
objective:
  magnitude_db: 1
  mode_band: [3, 10]
mode: linear
solver: {multistart: 2, seed: 1, threads: 2}
targets: {fn_pct: 10, zeta_pct: 20}
