# Locked two-stage damper with CPA: stepped-sine test (dissertation Tables 3.3, 3.6, 3.7):
# 150 Nm mean torque, 30 Nm dynamic torque, output speeds 1200/1500/1800/2000 rpm; band to
# 100 Hz so the CPA anti-resonance at order ~1.935 (38.7 / 48.4 / 58.1 / 64.5 Hz) and the
# ~98 Hz output shaft mode show. 87 tones, one per record; 0.2 Hz steps across
# the damper resonance (12.3-12.7 Hz), 2 Hz above 16 Hz plus a tone at each speed's valley.
# df = 0.2 Hz (10 s records) keeps the 100 Hz band cheap.
name: damper_cpa_locked
description: locked damper with CPA, stepped sine 1-100 Hz, fine steps across the damper resonance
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
  - {start: 1 Hz, stop: 9 Hz, step: 1 Hz}
  - {start: 9.6 Hz, stop: 15.6 Hz, step: 0.2 Hz}
  - {start: 16 Hz, stop: 100 Hz, step: 2 Hz}
  - 38.6 Hz
  - 48.4 Hz
  - 58.2 Hz
  - 64.4 Hz
excitation:
  tones_per_record: 1   # stepped sine: with this much friction tri-tone records interact (see one_stage_td_locked/plan.yaml)
  grouping: spaced
  phases: random
  seed: 3106
  per_point_phases: false
points:
  - {speed: 1200 rpm, mean_torque: 150 Nm, amplitude: 30 Nm, clutch: locked, label: 1200rpm}
  - {speed: 1500 rpm, mean_torque: 150 Nm, amplitude: 30 Nm, clutch: locked, label: 1500rpm}
  - {speed: 1800 rpm, mean_torque: 150 Nm, amplitude: 30 Nm, clutch: locked, label: 1800rpm}
  - {speed: 2000 rpm, mean_torque: 150 Nm, amplitude: 30 Nm, clutch: locked, label: 2000rpm}
