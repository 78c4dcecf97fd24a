# The model an engineer starts from for the cpa_pinned_cpa campaign: the nominal unmodified build
# of the CPA study with the CPA pinned (its nominal straight spring, 55 Nm/deg: the build's own
# specification is what the joint fit finds, configs/campaigns/cpa_study_joint/calibrate.yaml).
base: ../../models/cpa_study/unmodified.yaml
model: cpa_pinned_cpa
description: CPA study build B (CPA pinned), nominal values
pinned: [cpa]
