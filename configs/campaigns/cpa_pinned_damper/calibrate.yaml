# Calibration of the nominal pinned-damper build (baseline.yaml, a variant of
# configs/models/cpa_study/pinned_damper.yaml: design order 2, one CPA damping) against the
# shipped virtual-test campaign (datasets/cpa_pinned_damper.h5: 600/1200/1800/2100 rpm at
# 1/3/5/5 Nm).
#   ttfit fit configs/campaigns/cpa_pinned_damper/calibrate.yaml --out out/cpa_pd
#   ttfit compare configs/campaigns/cpa_pinned_damper/calibrate.yaml     (eq. 5.7 beside the model)
# Free: the CPA's tuning order and its one viscous damping. The band holds the notch at the
# tuning order at every speed (orders 1.8-2.1: 18-74 Hz) and the context tones; the
# anti-resonance order term pairs the valleys of model and test. The nominal model's single
# damping cannot follow the speed-dependent damping of the hardware: the residual pattern of
# the notch's depth and width across speeds is what `diagnose` is to read.
description: cpa_pinned_damper, nominal model (one CPA damping), linear fit
model: baseline.yaml
dataset: ../../../datasets/cpa_pinned_damper.h5
plan: plan.yaml
points: all
parameters:
  - {path: cpa.order, initial: 2, lower: 1.8, upper: 2.1}
  - {path: cpa.damping, initial: 0.002 Nm s/rad, lower: 1e-5 Nm s/rad, upper: 0.05 Nm s/rad, scale: log}
objective:
  magnitude_db: 1
  antiresonance_order: 1000
  antiresonance_orders: [1.8, 2.1]
mode: linear
solver: {multistart: 1, seed: 1, threads: 2}
