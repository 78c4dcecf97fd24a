# Chapter 5's CPA study, build D: the damper pinned (Figure 5.11; both stages 3500 Nm/deg springs
# in the dissertation, constraints here): pump, turbine and hub turn as one and only the CPA
# remains, so the anti-resonance at the tuning order is the pendulums' alone: the build the
# CPA's damping is estimated from (eq. 5.7, Tables 5.2-5.4). With the damper gone a rig torsion
# mode comes down into the band (the dissertation's 30 Hz; 24-25 Hz in this rig), which breaks
# the single-DOF assumption of eq. 5.7 at the speeds whose tuning order lies near it.
base: ../../campaigns/damper_cpa_locked/baseline.yaml
model: cpa_study_pinned_damper
description: CPA study, build D (damper pinned)
pinned: [arc_spring, straight_spring]
