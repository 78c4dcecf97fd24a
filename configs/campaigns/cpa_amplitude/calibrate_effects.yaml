# Calibration of the pinned-damper build with the pendulums' Coulomb friction free
# (baseline.yaml with `friction` on the CPA, as `diagnose` patches it) against the shipped
# amplitude campaign: one friction for all six points, with the order and the damping table.
#   ttfit fit configs/campaigns/cpa_amplitude/calibrate_effects.yaml --out out/cpa_amp_effects
# The CALIB states the effect class diagnosis found from the baseline (`cpa_friction`).
description: cpa_amplitude, viscous CPA with Coulomb friction, linear fit
model: model_effects.yaml
dataset: ../../../datasets/cpa_amplitude.h5
plan: plan.yaml
points: all
parameters:
  - {path: cpa.order, initial: 2, lower: 1.8, upper: 2.1}
  - {path: cpa.friction, lower: 0 Nm, upper: 5 Nm}
tables:
  - {path: cpa.damping, lower: 1e-5 Nm s/rad, upper: 0.05 Nm s/rad, scale: log}
objective:
  magnitude_db: 1
  antiresonance_order: 1000
  antiresonance_orders: [1.85, 2.05]
mode: linear
solver: {multistart: 1, seed: 1, threads: 2}
