# The model an engineer starts from for the cpa_unmodified campaign: the nominal unmodified build
# of the CPA study (configs/models/cpa_study/unmodified.yaml: arc spring 43 Nm/deg, straight
# spring 55 Nm/deg, design order 2, one CPA damping of 0.002 Nm s/rad), unchanged. The campaign
# is fitted jointly with the other builds: configs/campaigns/cpa_study_joint/calibrate.yaml.
base: ../../models/cpa_study/unmodified.yaml
model: cpa_unmodified
description: CPA study build A (unmodified), nominal values
