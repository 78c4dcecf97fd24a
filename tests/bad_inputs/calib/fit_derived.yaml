# motor.stiffness is derived by the speed source from J2's inertia and the bandwidth: the fitted
# model file has no place for it, so the CALIB is refused before any solving.
model: ../models/speed_source.yaml
dataset: ../../../datasets/dyno_2dof.h5
points: all
bands: [2, 50]
parameters:
  - {path: shaft.stiffness, lower: 600 Nm/rad, upper: 2500 Nm/rad}
  - {path: motor.stiffness, lower: 1e5 Nm/rad, upper: 1e7 Nm/rad}
mode: linear
solver: {multistart: 1, seed: 1, threads: 1}
