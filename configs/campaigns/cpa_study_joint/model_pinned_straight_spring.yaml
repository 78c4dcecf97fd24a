# Build C of the joint CPA-study calibration: the base model with the straight spring pinned
# (turbine and hub turn as one); the CPA and the arc spring act.
base: model_unmodified.yaml
model: cpa_study_pinned_straight_spring
description: CPA study build C (straight spring pinned), nominal values
pinned: [straight_spring]
