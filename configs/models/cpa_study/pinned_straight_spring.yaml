# Chapter 5's CPA study, build C: the straight spring set pinned (Figure 5.9; the dissertation
# modelled it as a 3500 Nm/deg spring, here a constraint): the turbine and the hub turn as one,
# the CPA and the arc spring stay active. The straight spring's loss goes with it; its
# damping and friction stay in the file and carry nothing.
base: ../../campaigns/damper_cpa_locked/baseline.yaml
model: cpa_study_pinned_straight_spring
description: CPA study, build C (straight spring pinned)
pinned: [straight_spring]
