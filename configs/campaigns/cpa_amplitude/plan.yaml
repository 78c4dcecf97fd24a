# CPA study, build D (damper pinned) at three dynamic torques per speed: the amplitude test of
# the pendulums' friction (dissertation section 5.6, Figure 5.18: at low excitation the
# anti-resonance moves and narrows). 150 Nm mean torque, 1200 and 1800 rpm, single tones at
# orders 1.85-2.05 in steps of 0.005 across the notch plus orders 1.5, 1.75, 2.2 and 2.5; the
# test matrix (matrix.csv, phases of seed 520) is written by make_matrix.py beside this file.
# Dynamic torques 0.75/1.5/3 Nm at 1200 rpm and 1.25/2.5/5 Nm at 1800 rpm: a factor 4 in
# torque, the largest keeping the pendulum swing at the notch <= 0.1 rad (cpa_pinned_damper's
# plan.yaml says why: the linear model is the pendulum's small-angle linearisation).
name: cpa_amplitude
description: CPA study build D (damper pinned), single tones across the tuning order at three torques per speed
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
  - {speed: 1200 rpm, mean_torque: 150 Nm, amplitude: 0.75 Nm, clutch: locked, label: 1200rpm_0.75Nm}
  - {speed: 1200 rpm, mean_torque: 150 Nm, amplitude: 1.5 Nm, clutch: locked, label: 1200rpm_1.5Nm}
  - {speed: 1200 rpm, mean_torque: 150 Nm, amplitude: 3 Nm, clutch: locked, label: 1200rpm_3Nm}
  - {speed: 1800 rpm, mean_torque: 150 Nm, amplitude: 1.25 Nm, clutch: locked, label: 1800rpm_1.25Nm}
  - {speed: 1800 rpm, mean_torque: 150 Nm, amplitude: 2.5 Nm, clutch: locked, label: 1800rpm_2.5Nm}
  - {speed: 1800 rpm, mean_torque: 150 Nm, amplitude: 5 Nm, clutch: locked, label: 1800rpm_5Nm}
