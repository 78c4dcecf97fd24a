# CPA study, build B (CPA pinned): single tones (one per record) across the damper mode (~13 Hz)
# and the rig modes above it, at two speeds (with the pendulums held, nothing in this build
# depends on speed but the operating point), 150 Nm mean torque. The test matrix (matrix.csv) is
# written by make_matrix.py beside this file.
name: cpa_pinned_cpa
description: CPA study build B (CPA pinned), single tones across the damper mode
sampling:
  fs: 1024 Hz
  settle: 4 s
  record: 40 s        # 3 blocks of 20 s at 50 % overlap
spectral:
  df: 0.05 Hz
  overlap: 0.5
  window: hann
  tone_tolerance: 0.005 Hz
records: matrix.csv
points:
  - {speed: 1200 rpm, mean_torque: 150 Nm, amplitude: 3 Nm, clutch: locked, label: 1200rpm}
  - {speed: 2100 rpm, mean_torque: 150 Nm, amplitude: 5 Nm, clutch: locked, label: 2100rpm}
