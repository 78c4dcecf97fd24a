# Confirmation plan of configs/tune/damper_isolation.yaml: the locked damper with CPA measured as
# the rig would, stepped sine 20-70 Hz in 1 Hz steps (one tone per record: the friction makes
# tri-tone records interact) at the tuning's four operating points.
name: damper_isolation_confirm
description: locked damper with CPA, stepped sine 20-70 Hz, 1 Hz steps
sampling:
  fs: 2048 Hz
  settle: 2 s
  record: 4 s          # 3 blocks of 2 s at 50 % overlap
spectral:
  df: 0.5 Hz
  overlap: 0.5
  window: hann
  tone_tolerance: 0.01 Hz
frequencies:
  - {start: 20 Hz, stop: 70 Hz, step: 1 Hz}
excitation:
  tones_per_record: 1
  grouping: spaced
  phases: random
  seed: 7
points:
  - {speed: 1200 rpm, mean_torque: 150 Nm, amplitude: 30 Nm, clutch: locked, label: 1200rpm}
  - {speed: 1500 rpm, mean_torque: 150 Nm, amplitude: 30 Nm, clutch: locked, label: 1500rpm}
  - {speed: 1800 rpm, mean_torque: 150 Nm, amplitude: 30 Nm, clutch: locked, label: 1800rpm}
  - {speed: 2000 rpm, mean_torque: 150 Nm, amplitude: 30 Nm, clutch: locked, label: 2000rpm}
