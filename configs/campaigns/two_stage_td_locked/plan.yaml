# Locked two-stage turbine damper: stepped-sine test (dissertation Tables 3.3, 3.5):
# 150 Nm mean torque, 15 Nm dynamic torque, output speeds 500/1000/1500/2000 rpm.
# 62 tones, one per record; 0.2 Hz steps across the damper resonance
# (fn 10.6-10.9 Hz, half-power band ~9.4-12 Hz).
name: two_stage_td_locked
description: locked two-stage TD, stepped sine 1-40 Hz, fine steps across the damper resonance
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
  - {start: 1 Hz, stop: 7 Hz, step: 1 Hz}
  - {start: 7.6 Hz, stop: 13.6 Hz, step: 0.2 Hz}
  - {start: 14 Hz, stop: 40 Hz, step: 1 Hz}
excitation:
  tones_per_record: 1   # stepped sine: with this much friction tri-tone records interact (see one_stage_td_locked/plan.yaml)
  grouping: spaced
  phases: random
  seed: 3105
  per_point_phases: false
points:
  - {speed: 500 rpm,  mean_torque: 150 Nm, amplitude: 15 Nm, clutch: locked, label: 500rpm}
  - {speed: 1000 rpm, mean_torque: 150 Nm, amplitude: 15 Nm, clutch: locked, label: 1000rpm}
  - {speed: 1500 rpm, mean_torque: 150 Nm, amplitude: 15 Nm, clutch: locked, label: 1500rpm}
  - {speed: 2000 rpm, mean_torque: 150 Nm, amplitude: 15 Nm, clutch: locked, label: 2000rpm}
