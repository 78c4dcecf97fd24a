# CPA study, build C (straight spring pinned): single tones (one per record) across its damper mode (~15.5 Hz)
# and dense across the CPA's tuning order, at the four speeds of build D (cpa_pinned_damper), with
# its 150 Nm mean torque and its dynamic torques (1/3/5/5 Nm keep the pendulum swing at or below
# 0.1 rad at the notch, where the linear model holds; see cpa_pinned_damper/plan.yaml). The test
# matrix (matrix.csv) is written by make_matrix.py beside this file. df 0.05 Hz puts every tone
# on the grid.
name: cpa_pinned_straight_spring
description: CPA study build C (straight spring pinned), single tones across the damper mode and the tuning order
sampling:
  fs: 1024 Hz         # the band ends at order 3 of 2100 rpm, 105 Hz
  settle: 4 s
  record: 40 s        # 3 blocks of 20 s at 50 % overlap
spectral:
  df: 0.05 Hz
  overlap: 0.5
  window: hann
  tone_tolerance: 0.005 Hz
records: matrix.csv
points:
  - {speed: 600 rpm, mean_torque: 150 Nm, amplitude: 1 Nm, clutch: locked, label: 600rpm}
  - {speed: 1200 rpm, mean_torque: 150 Nm, amplitude: 3 Nm, clutch: locked, label: 1200rpm}
  - {speed: 1800 rpm, mean_torque: 150 Nm, amplitude: 5 Nm, clutch: locked, label: 1800rpm}
  - {speed: 2100 rpm, mean_torque: 150 Nm, amplitude: 5 Nm, clutch: locked, label: 2100rpm}
