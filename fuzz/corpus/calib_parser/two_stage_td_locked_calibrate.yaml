# Calibration of the nominal (baseline) model of the locked two-stage turbine damper against the
# shipped virtual-test campaign (datasets/two_stage_td_locked.h5, 500/1000/1500/2000 rpm).
#   ttfit fit configs/campaigns/two_stage_td_locked/calibrate.yaml --out out/two_stage_td_locked
# Free: both stage stiffnesses, the Belleville friction f1, the stage-2 friction table and the
# stage-2 damping (the baseline has no ATF damping: stage2_loss stands in for it; the viscous
# losses of both stages and the ATF act on the ~10.7 Hz damper mode as one damper, so only one
# of them is fitted and stage1_loss is held).
# The baseline friction knots are 0/1000/2000/3000 rpm; the 3000 rpm knot has no test point
# between its neighbours and is held (fixed_knots).
# Stage stiffnesses: NO priors. The nominal values with the Table 3.9 tolerances (85 +- 2 and
# 28 +- 9 Nm/deg) contradict the data: with them the effects fit ends at K1 85.0, K2 31.8 Nm/deg
# with a 10x higher cost (0.171 vs 0.016 for K1 ~77) and every stage-2 friction knot 0.3-0.4 Nm
# too high (the dissertation's own tuned 77 Nm/deg is 4 sigma outside 85 +- 2). Centring the
# priors on Table 3.9's tuned 77/33 instead would hand the fit this campaign's answer. The data
# resolve the split on their own although the plate mode (~125 Hz) is far above the band: each
# stage's friction describing function depends on that stage's own deflection (s.e. without
# priors ~0.3 / 0.06 Nm/deg); the bounds are wide (K1 50-120, K2 15-60 Nm/deg).
# Objective: magnitude dB + phase (weight 0.03 = (0.09 dB / 0.57 deg)^2, the inverse noise
# variances per tone at 40 dB SNR; in the effects fit it moves the 500 rpm friction knot from
# -14.5 % to -8.9 % of the truth) + fn (1000) + zeta (100) as in one_stage_td_locked.
description: two_stage_td_locked, baseline model, linear (describing-function) fit 3-18 Hz
model: baseline.yaml
dataset: ../../../datasets/two_stage_td_locked.h5
plan: plan.yaml
points: all
bands: [3, 18]
parameters:
  - {path: stage1.stiffness, initial: 85 Nm/deg, lower: 50 Nm/deg, upper: 120 Nm/deg}
  - {path: "stage2.stiffness[0]", initial: 28 Nm/deg, lower: 15 Nm/deg, upper: 60 Nm/deg}
  - {path: stage1_fric.torque, lower: 0 Nm, upper: 40 Nm}
  - {path: stage2_loss.damping, lower: 0.001 Nm s/rad, upper: 20 Nm s/rad, scale: log}
tables:
  - {path: stage2_fric.torque, lower: 0 Nm, upper: 20 Nm, fixed_knots: [3000 rpm]}
objective:
  magnitude_db: 1
  fn: 1000
  zeta: 100
  phase_deg: 0.03
  mode_band: [5, 18]
mode: linear
solver: {multistart: 3, seed: 1, threads: 2}
targets: {fn_pct: 10, zeta_pct: 20}
