# dyno_2dof: chapter-2 sine dwell as the text tested (section 2.6): 1-50 Hz at 1 Hz steps, one
# tone per record, no speed (these models have no speed controller), no mean torque, 10 Nm.
# 50 records of 4 s (de constants of the lightest mode: zeta ~0.01 at 22 Hz gives tau ~0.7 s).
name: dyno_2dof
description: dyno_2dof sine dwell 1-50 Hz at 1 Hz steps
sampling:
  fs: 512 Hz          # ten times the highest tone; small enough to ship the raw records
  settle: 8 s
  record: 4 s
spectral:
  df: 0.5 Hz
  overlap: 0.5
  window: hann
  tone_tolerance: 0.01 Hz
frequencies: {start: 1 Hz, stop: 50 Hz, step: 1 Hz}
excitation:
  tones_per_rec	ord: 1
  phases: zero
points:
  - {speed: 0 rpm, mean_torqu as the text tested (section 2.6): 1-50 Hz at 1 Hz ste}
