# Chapter 5's CPA study: the unmodified build (A in Figure 5.1) of the damper with CPA. One base
# model (the nominal locked damper with CPA in the rig, configs/campaigns/damper_cpa_locked/
# baseline.yaml: arc spring pump -> turbine, CPA on the turbine, straight spring -> hub) and
# four short variants (docs/model_format.md "Variants", "Pinned hardware"):
#   unmodified.yaml              A: everything active
#   pinned_cpa.yaml              B: pendulums held, their inertia lumped into the turbine
#   pinned_straight_spring.yaml  C: turbine and hub turn as one (CPA and arc spring active)
#   pinned_damper.yaml           D: pump, turbine and hub turn as one (CPA active)
#   build/ttfit frf configs/models/cpa_study/pinned_damper.yaml --speed 1200 --mean-torque 30
base: ../../campaigns/damper_cpa_locked/baseline.yaml
model: cpa_study_unmodified
description: CPA study, build A (unmodified), nominal values
