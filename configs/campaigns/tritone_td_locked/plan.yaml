# Tri-tone test of the locked one-stage turbine damper (dissertation appendix A.3 style:
# three tones per record, spread across the band, random phases): 2-100 Hz, fine steps across
# the damper resonance, 25 records per point instead of 75 sine dwells.
# Window: every tone and every intermodulation product of a record's tones sits on the 0.5 Hz
# grid of a 2 s block, so the uniform window separates them exactly; with Hann a strong
# product one line from a tone (3 x 12.5 Hz = 37.5 Hz next to the 37 Hz tone) leaks half its
# amplitude into that tone's line, which the linear model does not reproduce (up to 12 % there).
name: tritone_td_locked
description: locked one-stage TD, tri-tone 2-100 Hz, 0.5 Hz steps across the damper resonance
sampling:
  fs: 2048 Hz
  settle: 3 s         # > 5 time constants of the 1 Hz controller and 10 Hz damper modes
  record: 4 s         # 3 blocks of 2 s at 50 % overlap
spectral:
  df: 0.5 Hz
  overlap: 0.5
  window: uniform     # the lab's choice (appendix A.1): no leakage between the record's lines, see below
  tone_tolerance: 0.01 Hz
frequencies:
  - {start: 2 Hz, stop: 7 Hz, step: 1 Hz}
  - {start: 7.5 Hz, stop: 13 Hz, step: 0.5 Hz}
  - {start: 14 Hz, stop: 40 Hz, step: 1 Hz}
  - {start: 42 Hz, stop: 100 Hz, step: 2 Hz}
excitation:
  tones_per_record: 3
  grouping: spaced
  phases: random
  seed: 1217
  per_point_phases: false
points:
  - {speed: 750 rpm,  mean_torque: 150 Nm, amplitude: 10 Nm, clutch: locked, label: 750rpm}
  - {speed: 1250 rpm, mean_torque: 150 Nm, amplitude: 10 Nm, clutch: locked, label: 1250rpm}
  - {speed: 1500 rpm, mean_torque: 150 Nm, amplitude: 10 Nm, clutch: locked, label: 1500rpm}
  - {speed: 2000 rpm, mean_torque: 150 Nm, amplitude: 10 Nm, clutch: locked, label: 2000rpm}
