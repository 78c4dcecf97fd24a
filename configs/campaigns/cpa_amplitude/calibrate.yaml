# Calibration of the viscous CPA (baseline.yaml: the damping table of speed, no friction)
# against the shipped amplitude campaign (datasets/cpa_amplitude.h5: 1200 and 1800 rpm, each at
# three dynamic torques).
#   ttfit fit configs/campaigns/cpa_amplitude/calibrate.yaml --out out/cpa_amp
#   ttfit diagnose configs/campaigns/cpa_amplitude/calibrate.yaml --out out/cpa_amp_diagnosis
# Free: the tuning order and the damping at the two speeds. One damping per speed cannot give
# the notch the depth it has at every torque (the friction holds the pendulums more, the less
# they are driven): the residuals at the notch grow as the torque falls, which is what
# `diagnose` is to read.
description: cpa_amplitude, viscous CPA (no friction), linear fit
model: baseline.yaml
dataset: ../../../datasets/cpa_amplitude.h5
plan: plan.yaml
points: all
parameters:
  - {path: cpa.order, initial: 2, lower: 1.8, upper: 2.1}
tables:
  - {path: cpa.damping, lower: 1e-5 Nm s/rad, upper: 0.05 Nm s/rad, scale: log}
objective:
  magnitude_db: 1
  antiresonance_order: 1000
  antiresonance_orders: [1.85, 2.05]
mode: linear
solver: {multistart: 1, seed: 1, threads: 2}
