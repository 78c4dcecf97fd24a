# Build D of the joint CPA-study calibration: the base model with both damper stages pinned
# (pump, turbine and hub turn as one): only the CPA acts, so its notch is the pendulums' own.
base: model_unmodified.yaml
model: cpa_study_pinned_damper
description: CPA study build D (damper pinned), nominal values
pinned: [arc_spring, straight_spring]
