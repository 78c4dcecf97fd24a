# Locked one-stage conventional damper: stepped-sine test (dissertation Tables 3.3, 3.8):
# 150 Nm mean torque, 40 Nm dynamic torque, output speeds 750/1200/1500/2000 rpm.
# 67 tones, one per record; 0.2 Hz steps across the broad damper resonance
# (fn 4.7-7.3 Hz, half-power band down to ~3.3 Hz).
name: one_stage_cd_locked
description: locked one-stage CD, stepped sine 1-40 Hz, fine steps across the damper resonance
sampling:
  fs: 2048 Hz
  settle: 3 s         # the virtual test lengthens it to ln(1e4) time constants of the slowest mode when needed
  record: 10 s        # 3 blocks of 5 s at 50 % overlap
spectral:
  df: 0.2 Hz
  overlap: 0.5
  window: hann
  tone_tolerance: 0.01 Hz
frequencies:
  - 1 Hz
  - 2 Hz
  - {start: 3 Hz, stop: 9.6 Hz, step: 0.2 Hz}
  - {start: 10 Hz, stop: 40 Hz, step: 1 Hz}
excitation:
  tones_per_record: 1   # stepped sine: with this much friction tri-tone records interact (see one_stage_td_locked/plan.yaml)
  grouping: spaced
  phases: random
  seed: 3107
  per_point_phases: false
points:
  - {speed: 750 rpm,  mean_torque: 150 Nm, amplitude: 40 Nm, clutch: locked, label: 750rpm}
  - {speed: 1200 rpm, mean_torque: 150 Nm, amplitude: 40 Nm, clutch: locked, label: 1200rpm}
  - {speed: 1500 rpm, mean_torque: 150 Nm, amplitude: 40 Nm, clutch: locked, label: 1500rpm}
  - {speed: 2000 rpm, mean_torque: 150 Nm, amplitude: 40 Nm, clutch: locked, label: 2000rpm}
