# The model an engineer starts from for the cpa_pinned_straight_spring campaign: the nominal
# pinned-straight-spring build of the CPA study (configs/models/cpa_study/
# pinned_straight_spring.yaml: arc spring 43 Nm/deg, design order 2, one CPA damping of 0.002
# Nm s/rad), unchanged. Fitted jointly with the other builds: configs/campaigns/cpa_study_joint/
# calibrate.yaml.
base: ../../models/cpa_study/pinned_straight_spring.yaml
model: cpa_pinned_straight_spring
description: CPA study build C (straight spring pinned), nominal values
