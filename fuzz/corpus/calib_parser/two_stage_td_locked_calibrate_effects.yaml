# Calibration of the locked two-stage turbine damper with a model that contains the rig's effect
# classes (model_effects.yaml: ATF damping across the damper, stage-2 friction knots at the test
# speeds, started from the baseline values) against the shipped virtual-test campaign. Issue goal
# at every speed: fn error < 1 %, zeta error < 5 %, friction knots within 10 %
# (tests/estimation/calibration/shipped_campaigns_test.cpp).
#   ttfit fit configs/campaigns/two_stage_td_locked/calibrate_effects.yaml --out out/two_stage_td_effects
# The linear fit takes ~0.2 s per start; the time-domain polish (polish: below) runs the
# virtual test of the plan (the stage-2 knee needs CVODE BDF: ~3 s of CPU per point
# evaluation) by surrogate steps: 5 steps, 36 virtual tests, 1.9 min in all on the idle
# machine, time-domain cost 0.50297 -> 0.0043397 (LM with jacobian: linear reached the same
# cost in 80 virtual tests, 4-8 min). It removes the describing function's bias: 500 rpm knot
# -8.9 % -> +0.01 %, K1 -2.5 % -> -0.01 % (docs/calibration_format.md).
# Stiffness (no priors) and objective as in calibrate.yaml. The stage
# losses (stage1_loss structural = viscous eta K/(2 pi 70 Hz), stage2_loss viscous) are held at
# the baseline: with the plate mode out of band they act on the damper mode as one viscous
# damper in parallel with atf_damping, so only the sum is identifiable.
description: two_stage_td_locked, model with ATF damping and per-speed stage-2 friction, linear fit 3-18 Hz
model: model_effects.yaml
dataset: ../../../datasets/two_stage_td_locked.h5
plan: plan.yaml
points: all
bands: [3, 18]
parameters:
  - {path: stage1.stiffness, initial: 85 Nm/deg, lower: 50 Nm/deg, upper: 120 Nm/deg}
  - {path: "stage2.stiffness[0]", initial: 28 Nm/deg, lower: 15 Nm/deg, upper: 60 Nm/deg}
  - {path: stage1_fric.torque, lower: 0 Nm, upper: 40 Nm}
  - {path: atf_damping.damping, lower: 0 Nm/rpm, upper: 2 Nm/rpm}
tables:
  - {path: stage2_fric.torque, lower: 0 Nm, upper: 20 Nm}
objective:
  magnitude_db: 1
  fn: 1000
  zeta: 100
  phase_deg: 0.03
  mode_band: [5, 18]
mode: linear
solver: {multistart: 3, seed: 1, threads: 2}
polish: {mode: time, jacobian: linear, method: surrogate}
targets: {fn_pct: 1, zeta_pct: 5}
