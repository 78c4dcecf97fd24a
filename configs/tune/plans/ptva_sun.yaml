# Confirmation plan of configs/tune/ptva_sun.yaml: the sun pTVA on the 2-DOF dyno measured as
# the rig would, stepped sine 2-40 Hz in 0.5 Hz steps (1 Nm, the dyno at rest). The model is
# linear, so the virtual test must agree with the linear TTFRF to the processing's precision.
name: ptva_sun_confirm
description: sun pTVA on the dyno, stepped sine 2-40 Hz, 0.5 Hz steps
sampling:
  fs: 1024 Hz
  settle: 1 s
  record: 4 s          # 3 blocks of 2 s at 50 % overlap
spectral:
  df: 0.5 Hz
  overlap: 0.5
  window: hann
  tone_tolerance: 0.01 Hz
frequencies:
  - {start: 2 Hz, stop: 40 Hz, step: 0.5 Hz}
excitation:
  tones_per_record: 1
  grouping: spaced
  phases: random
  seed: 11
points:
  - {speed: 0 rpm, mean_torque: 0 Nm, amplitude: 1 Nm, clutch: locked, label: rest}
