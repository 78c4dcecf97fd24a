name: ok
sampling: {fs: 512 Hz, settle: 1 s, record: 4 s}
spectral: {df: 0.5 Hz, overlap: nan, window: hann}
frequencies: {start: 1 Hz, stop: 20 Hz, step: 1 Hz}
excitation: {tones_per_record: 1, phases: random, seed: 7}
points:
  - {speed: 750 rpm, mean_torque: 10 Nm, amplitude: 5 Nm}
