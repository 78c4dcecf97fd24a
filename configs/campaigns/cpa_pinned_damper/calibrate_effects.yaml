# Calibration of the pinned-damper build with the CPA damping as a table of speed
# (model_effects.yaml) against the shipped virtual-test campaign: the chapter-5 estimate of the
# CPA's damping table (Table 5.4) by fitting, to stand beside eq. 5.7's reading of each notch
# (`ttfit compare` of the fitted model).
#   ttfit fit configs/campaigns/cpa_pinned_damper/calibrate_effects.yaml --out out/cpa_pd_effects
# Free: the tuning order and the four damping knots (600/1200/1800/2100 rpm). Issue goal: every
# knot within 15 % of the truth (tests/estimation/calibration/shipped_campaigns_test.cpp).
description: cpa_pinned_damper, CPA damping table of speed, linear fit
model: model_effects.yaml
dataset: ../../../datasets/cpa_pinned_damper.h5
plan: plan.yaml
points: all
parameters:
  - {path: cpa.order, initial: 2, lower: 1.8, upper: 2.1}
tables:
  - {path: cpa.damping, lower: 1e-5 Nm s/rad, upper: 0.05 Nm s/rad, scale: log}
objective:
  magnitude_db: 1
  antiresonance_order: 1000
  antiresonance_orders: [1.8, 2.1]
mode: linear
solver: {multistart: 1, seed: 1, threads: 2}
