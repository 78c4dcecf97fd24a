# The four locked-damper campaigns side by side: the automated counterpart of the
# dissertation's Table 3.9 (tuned damper parameters of four dampers). Each job is the campaign's
# CALIB with its effect classes (ATF damping, friction at the test speeds); `polish: false` runs
# their linear fits only (seconds each; `polish: true` adds each CALIB's time-domain polish,
# minutes each).
#   build/ttfit batch configs/batches/locked_dampers.yaml --out out/locked_dampers --jobs 2
name: locked_dampers
description: Table 3.9 - the tuned parameters of the one-stage TD, two-stage TD, damper with CPA and one-stage CD dampers
polish: false
jobs:
  - {id: one_stage_td, calib: ../campaigns/one_stage_td_locked/calibrate_effects.yaml}
  - {id: two_stage_td, calib: ../campaigns/two_stage_td_locked/calibrate_effects.yaml}
  - {id: damper_with_cpa, calib: ../campaigns/damper_cpa_locked/calibrate_effects.yaml}
  - {id: one_stage_cd, calib: ../campaigns/one_stage_cd_locked/calibrate_effects.yaml}
