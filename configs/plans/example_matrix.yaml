# Replay of a test matrix measured elsewhere: the lab's own records (tones and phases of each
# record) instead of a generated frequency list. Format: docs/plan_format.md.
#   ttfit plan configs/plans/example_matrix.yaml --out plan.csv
# The matrix (example_matrix.csv, next to this file) is in the CSV format `ttfit plan` writes;
# its `point` column names the points below. Here both points play the same tones, the second
# with phases of its own, so the records are kept per point.
name: example_matrix
description: lab test matrix, tri-tone, two operating points of a locked converter

sampling:
  fs: 2048 Hz
  settle: 10 s        # load time before each record
  record: 20 s        # acquired record: 3 blocks of 10 s at 50 % overlap

spectral:
  df: 0.1 Hz          # every tone of the matrix must lie on this grid
  overlap: 0.5
  window: hann
  tone_tolerance: 0.01 Hz

# replaces `frequencies:` and `excitation:`; the same records inline would read
#   records:
#     - {tones: [8.2 Hz, 29 Hz, 62 Hz], phases: [12 deg, 200 deg, 45 deg]}
#     - ...
records: example_matrix.csv

points:
  - {speed: 600 rpm,  mean_torque: 150 Nm, amplitude: 10 Nm, clutch: locked, label: 600rpm_10Nm}
  - {speed: 1200 rpm, mean_torque: 150 Nm, amplitude: 20 Nm, clutch: locked, label: 1200rpm_20Nm}
