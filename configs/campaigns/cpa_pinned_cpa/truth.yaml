# Truth model of the synthetic cpa_pinned_cpa campaign (input to `ttfit synth`): chapter 5's
# build B, the CPA pinned (Figure 5.10: the pendulums' inertia lumped into the turbine), both
# damper stages active: a variant of build A's truth (same converter, same arc spring, 48 Nm/deg).
# The dissertation found this build's damper mode off the others' and traced it to a different
# damper specification (section 5.5): hidden here as this build's own straight spring,
# 70 Nm/deg (build A's is 58, nominal 55). No fitting command reads this file.
# hidden_effects:
#   - arc_spring.stiffness 48 Nm/deg (nominal 43), as build A
#   - straight_spring.stiffness 70 Nm/deg (nominal 55): this build's own specification
base: ../cpa_unmodified/truth.yaml
model: cpa_pinned_cpa_truth
description: CPA study build B (CPA pinned), truth of the synthetic campaign
pinned: [cpa]
set:
  straight_spring.stiffness: 70 Nm/deg
