# The joint calibration of calibrate.yaml (builds A-D of chapter 5's CPA study), then a
# time-domain polish of all four builds at once from the linear optimum: each build's virtual
# test of its own plan (the dataset's records, from their periodic states), surrogate steps.
# Why: the linear fit sees the 5 Nm friction across build A's and B's straight spring through its
# describing function, which overstates the damper mode's damping at 1800 and 2100 rpm (the truth
# itself, `ttfit compare configs/campaigns/cpa_unmodified/truth.yaml datasets/cpa_unmodified.h5`:
# zeta +14 % there). The polish evaluates the models as the rig was tested, so what is left is
# the model's, not the evaluator's.
#   ttfit fit configs/campaigns/cpa_study_joint/calibrate_polish.yaml --out out/cpa_joint_polish
# (linear fit in under a second, then the polish: minutes; the README's CPA section has the figures)
description: CPA study, builds A, B, C and D fitted jointly, linear fit then a joint time-domain polish
builds:
  - name: unmodified
    model: model_unmodified.yaml
    dataset: ../../../datasets/cpa_unmodified.h5
    plan: ../cpa_unmodified/plan.yaml
  - name: pinned_cpa
    model: model_pinned_cpa.yaml
    dataset: ../../../datasets/cpa_pinned_cpa.h5
    plan: ../cpa_pinned_cpa/plan.yaml
    objective: {magnitude_db: 1}      # no CPA, no notch at the tuning order
  - name: pinned_straight_spring
    model: model_pinned_straight_spring.yaml
    dataset: ../../../datasets/cpa_pinned_straight_spring.h5
    plan: ../cpa_pinned_straight_spring/plan.yaml
  - name: pinned_damper
    model: model_pinned_damper.yaml
    dataset: ../../../datasets/cpa_pinned_damper.h5
    plan: ../cpa_pinned_damper/plan.yaml
parameters:
  - {path: cpa.order, initial: 2, lower: 1.8, upper: 2.1, builds: [unmodified, pinned_straight_spring, pinned_damper]}
  - {path: arc_spring.stiffness, lower: 30 Nm/deg, upper: 70 Nm/deg, builds: [unmodified, pinned_cpa, pinned_straight_spring]}
  - {path: straight_spring.stiffness, lower: 30 Nm/deg, upper: 110 Nm/deg, builds: [unmodified, pinned_cpa], per_build: true}
tables:
  - {path: cpa.damping, lower: 1e-5 Nm s/rad, upper: 0.05 Nm s/rad, scale: log,
     builds: [unmodified, pinned_straight_spring, pinned_damper]}
objective:
  magnitude_db: 1
  antiresonance_order: 1000
  antiresonance_orders: [1.8, 2.1]
mode: linear
solver: {multistart: 1, seed: 1, threads: 2}
polish: {mode: time, method: surrogate}
