model: ../models/ok.yaml
dataset: ../../../datasets/dyno_2dof.h5
points: all
bands: [2, 50]
parameters:
  - {path: shaft.stiffness, lower: 600 Nm/rad, upper: 2500 Nm/rad}
  - {path: shaft.damping, lower: 0.01 Nm s/rad, upper: 2 Nm s/rad, scale: log}
objective:
  magnitude_db: 0x1
mode: linear
solver: {multistart: 1, seed: 1, threads: 1}
