# Locked one-stage turbine damper: stepped-sine test (dissertation Tables 3.3-3.4):
# 150 Nm mean torque, 10 Nm dynamic torque, output speeds 750/1250/1500/2000 rpm.
# One tone per record: with this much friction a tri-tone record is not equivalent to three
# sine dwells (the resonant tone makes the friction slip for the other two, lowering their
# transmissibility by up to 60 % above resonance), so the campaign uses the sine dwell that
# the describing-function linear model represents.
name: one_stage_td_locked
description: locked one-stage TD, stepped sine 1-40 Hz, fine steps across the damper resonance
sampling:
  fs: 2048 Hz
  settle: 3 s         # > 5 time constants of the 1 Hz controller and 10 Hz damper modes (the virtual test lengthens it when needed)
  record: 10 s        # 3 blocks of 5 s at 50 % overlap
spectral:
  df: 0.2 Hz
  overlap: 0.5
  window: hann
  tone_tolerance: 0.01 Hz
frequencies:
  - {start: 1 Hz, stop: 7 Hz, step: 1 Hz}
  - {start: 7.4 Hz, stop: 12.6 Hz, step: 0.2 Hz}
  - {start: 13 Hz, stop: 40 Hz, step: 1 Hz}
excitation:
  tones_per_record: 1
  grouping: spaced
  phases: random
  seed: 3104
  per_point_phases: false
points:
  - {speed: 750 rpm,  mean_torque: 150 Nm, amplitude: 10 Nm, clutch: locked, label: 750rpm}
  - {speed: 1250 rpm, mean_torque: 150 Nm, amplitude: 10 Nm, clutch: locked, label: 1250rpm}
  - {speed: 1500 rpm, mean_torque: 150 Nm, amplitude: 10 Nm, clutch: locked, label: 1500rpm}
  - {speed: 2000 rpm, mean_torque: 150 Nm, amplitude: 10 Nm, clutch: locked, label: 2000rpm}
