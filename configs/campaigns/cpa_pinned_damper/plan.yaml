# CPA study, build D (damper pinned): the test of the pendulums' own anti-resonance (dissertation
# section 5.4, Tables 5.1 and 5.2): 150 Nm mean torque, the speeds this build was tested at
# (600/1200/1800/2100 rpm). Single tones (one per record, as the dissertation's single-tone CPA
# tests), dense across the tuning order so the notch's 3 dB-up bandwidth holds several tones:
# orders 1.80-2.10 in steps of 0.01 (1.85-2.05 in 0.005 at 600 rpm, where the notch is 0.3 Hz
# wide), plus orders 1, 1.25, 1.5, 1.65, 1.75, 2.2, 2.4, 2.7 and 3 for the context (the rig
# modes near 24 and 74 Hz). The test matrix (matrix.csv: the tones in Hz at each speed, random
# phases of seed 519) is written by make_matrix.py beside this file. df 0.05 Hz puts every tone
# on the grid.
# Dynamic torque per speed, 1/3/5/5 Nm, not Table 5.1's 15 and 50 Nm: at the notch the pendulums
# carry the whole dynamic torque, so they swing psi = T / (m R r Omega^2), which for this CPA at
# 15 Nm is 1.9 rad at 600 rpm and 0.16 rad at 2100 rpm; the circular pendulum then softens (its
# notch moved from order 1.945 at 15 Nm to 1.859 at 50 Nm at 600 rpm in a first synthesis) and
# the linear model, the small-angle linearisation, cannot follow. These torques keep psi at or
# below 0.1 rad at every speed (at 7 and 10 Nm the 2100 rpm notch still sat 0.7 % low).
name: cpa_pinned_damper
description: CPA study build D (damper pinned), single tones across the tuning order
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
