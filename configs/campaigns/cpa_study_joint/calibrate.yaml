# Joint calibration of the four builds of one converter (chapter 5's CPA study, Table 5.1): A as
# built, B with the CPA pinned, C with the straight spring pinned, D with the damper pinned, each
# against its own virtual-test campaign (cpa_unmodified, cpa_pinned_cpa,
# cpa_pinned_straight_spring, cpa_pinned_damper). One fit finds what the builds share and what
# differs:
#   - the CPA (tuning order and damping table of speed): shared by A, C and D (pinned in B);
#   - the arc spring: shared by A, B and C (pinned in D);
#   - the straight spring: one value per build (B had its own damper specification), A and B
#     (pinned in C and D).
#   ttfit fit configs/campaigns/cpa_study_joint/calibrate.yaml --out out/cpa_joint
# Goal (tests/estimation/calibration/joint_calibration_test.cpp): every damping knot within 15 %
# of the truth, the stiffnesses within 2 %. Each build's fitted model is written to
# builds/NAME/fitted_model.yaml with its compare.json.
description: CPA study, builds A, B, C and D fitted jointly, linear fit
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
