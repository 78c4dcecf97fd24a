# Chapter 5's CPA study, build B: the CPA pinned (Figure 5.10: the pendulums' inertia lumped
# into the turbine and intermediate plate), both damper stages active. The dissertation found
# this build's damper mode clearly off the others' and traced it to a different damper
# specification (section 5.5): a variant may override values. The straight spring here is our
# own guess at such a specification (the dissertation gives no value).
base: ../../campaigns/damper_cpa_locked/baseline.yaml
model: cpa_study_pinned_cpa
description: CPA study, build B (CPA pinned), own damper specification
pinned: [cpa]
set:
  straight_spring.stiffness: 70 Nm/deg   # not the unmodified build's 55 Nm/deg
