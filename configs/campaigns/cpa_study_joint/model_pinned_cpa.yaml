# Build B of the joint CPA-study calibration: the base model with the CPA pinned (the
# pendulums' inertia lumped into the turbine). Its straight spring is fitted on its own
# (calibrate.yaml: per_build): the dissertation's pinned-CPA build had its own damper
# specification.
base: model_unmodified.yaml
model: cpa_study_pinned_cpa
description: CPA study build B (CPA pinned), nominal values
pinned: [cpa]
