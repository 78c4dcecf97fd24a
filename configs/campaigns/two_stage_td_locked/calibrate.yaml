# Calibration of the nominal (baseline) model of the locked two-stage turbine damper against the
# shipped virtual-test campaign (datasets/two_stage_td_locked.h5, 500/1000/1500/2000 rpm).
#   ttfit fit configs/campaigns/two_stage_td_locked/calibrate.yaml --out out/two_stage_td_locked
# Free: both stage stiffnesses with priors = the nominal values of Table 3.1 (85 / 28 Nm/deg)
# with the manufacturer's tolerances of Table 3.9 (+-2 / +-9 Nm/deg), the Belleville friction
# f1, the stage-2 friction table and the stage-2 damping. The two stages are in series through a
# 0.01 kg m^2 plate whose own mode (~125 Hz) is far above the band: the data fix only the series
# stiffness K1 K2 / (K1 + K2) of the ~10.7 Hz damper mode, and the split comes from the priors
# (the tight +-2 on stage 1 holds K1, stage 2 takes the rest). Likewise the viscous losses of the
# two stages act as one damper on the mode, so only stage2_loss is fitted (stage1_loss held).
# The baseline friction knots are 0/1000/2000/3000 rpm; the 3000 rpm knot has no test point
# between its neighbours and is held (fixed_knots).
description: two_stage_td_locked, baseline model, linear (describing-function) fit 3-18 Hz
model: baseline.yaml
dataset: ../../../datasets/two_stage_td_locked.h5
plan: plan.yaml
points: all
bands: [3, 18]
parameters:
  - {path: stage1.stiffness, initial: 85 Nm/deg, lower: 50 Nm/deg, upper: 120 Nm/deg, prior: "85 ± 2 Nm/deg"}
  - {path: stage2.stiffness, initial: 28 Nm/deg, lower: 10 Nm/deg, upper: 60 Nm/deg, prior: "28 ± 9 Nm/deg"}
  - {path: stage1_fric.torque, lower: 0 Nm, upper: 40 Nm}
  - {path: stage2_loss.damping, lower: 0.001 Nm s/rad, upper: 20 Nm s/rad, scale: log}
tables:
  - {path: stage2_fric.torque, lower: 0 Nm, upper: 20 Nm, fixed_knots: [3000 rpm]}
objective:
  magnitude_db: 1
  fn: 1000
  zeta: 100
  mode_band: [5, 18]
mode: linear
solver: {multistart: 3, seed: 1, threads: 2}
targets: {fn_pct: 10, zeta_pct: 20}
