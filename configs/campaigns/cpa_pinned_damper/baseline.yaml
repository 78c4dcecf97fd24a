# The model an engineer starts from for the cpa_pinned_damper campaign: the nominal pinned-damper
# build of the CPA study (configs/models/cpa_study/pinned_damper.yaml: design order 2, one CPA
# damping of 0.002 Nm s/rad, the damper_cpa_locked rig), unchanged: a variant of that variant.
base: ../../models/cpa_study/pinned_damper.yaml
model: cpa_pinned_damper
description: CPA study build D (damper pinned), nominal values
