# Stepped tri-tone test matrix in the style of dissertation appendix A.3 (Table 5.1 operating
# conditions, the lab's CPA frequency vector). Format: docs/plan_format.md.
#   ttfit plan configs/plans/example_tritone.yaml --out plan.csv
name: example_tritone
description: CPA torque converter, locked clutch, tri-tone spaced excitation

sampling:
  fs: 2048 Hz
  settle: 10 s        # load time before each record (the lab's t_L)
  record: 20 s        # acquired record: 3 blocks of 10 s at 50 % overlap

spectral:
  df: 0.1 Hz
  overlap: 0.5
  window: hann
  tone_tolerance: 0.01 Hz

# freqs = [1:7, (40:60)/5, 13:27, (140:160)/5, 33:40, 42:2:100]
frequencies:
  - {start: 1 Hz, stop: 7 Hz, step: 1 Hz}
  - {start: 8 Hz, stop: 12 Hz, step: 0.2 Hz}
  - {start: 13 Hz, stop: 27 Hz, step: 1 Hz}
  - {start: 28 Hz, stop: 32 Hz, step: 0.2 Hz}
  - {start: 33 Hz, stop: 40 Hz, step: 1 Hz}
  - {start: 42 Hz, stop: 100 Hz, step: 2 Hz}

excitation:
  tones_per_record: 3
  grouping: spaced     # tones of a record spread across the band (the lab's spacing = 1)
  phases: random       # integer degrees 0..359, reproducible from the seed
  seed: 20211202
  per_point_phases: false

points:
  - {speed: 600 rpm,  mean_torque: 150 Nm, amplitude: 10 Nm, clutch: locked, label: 600rpm_10Nm}
  - {speed: 900 rpm,  mean_torque: 150 Nm, amplitude: 10 Nm, clutch: locked, label: 900rpm_10Nm}
  - {speed: 1200 rpm, mean_torque: 150 Nm, amplitude: 10 Nm, clutch: locked, label: 1200rpm_10Nm}
  - {speed: 1500 rpm, mean_torque: 150 Nm, amplitude: 20 Nm, clutch: locked, label: 1500rpm_20Nm}
  - {speed: 1800 rpm, mean_torque: 150 Nm, amplitude: 20 Nm, clutch: locked, label: 1800rpm_20Nm}
  - {speed: 2100 rpm, mean_torque: 150 Nm, amplitude: 20 Nm, clutch: locked, label: 2100rpm_20Nm}
