# Truth model of the synthetic cpa_pinned_straight_spring campaign (input to `ttfit synth`):
# chapter 5's build C, the straight spring pinned (Figure 5.9: turbine and hub turn as one; a
# constraint here, the dissertation's 3500 Nm/deg spring), the CPA and the arc spring active: a
# variant of build A's truth (the same converter: CPA order 1.95 with Table 5.4's damping, arc
# spring 48 Nm/deg). No fitting command reads this file.
# hidden_effects:
#   - tuning order 1.95 (design 2), CPA damping vs speed (Table 5.4), as build A
#   - arc_spring.stiffness 48 Nm/deg (nominal 43), as build A
base: ../cpa_unmodified/truth.yaml
model: cpa_build_c_truth   # short: the dataset description must fit a UFF58 ID line (80 characters)
description: CPA study build C (straight spring pinned), truth of the synthetic campaign
pinned: [straight_spring]
