name: ok
sampling: {fs: 512 Hz, settle: 1 s, record: 4 s}
spectral: {df: 0.5 Hz, overlap: 0.5, window: hann}
records: matrix_speed.csv
points:
  - {speed: 750 rpm, mean_torque: 10 Nm, amplitude: 5 Nm, label: p750}
