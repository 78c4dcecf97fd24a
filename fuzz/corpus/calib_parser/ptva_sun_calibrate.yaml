# Calibration of the sun pTVA on the design dyno (baseline.yaml: Table 2.2 on Table 2.1 design)
# against the shipped sine-dwell campaign (datasets/ptva_sun.h5, 1-50 Hz at 1 Hz).
#   ttfit fit configs/campaigns/ptva_sun/calibrate.yaml --out out/ptva_sun
# Free: shaft stiffness and damping, rubber stiffness and damping, and the dyno inertias J1
# (motor + carrier and planets) and J2. Unlike the bare dyno (dyno_2dof/calibrate.yaml), the
# absorber gives the TTFRF an absolute scale: its anti-resonance lies at sqrt(K34/J4)
# (~11.9 Hz) whatever J1, J2 and K12 are, and the absorber inertia J4 (a machined collar) and the
# gear inertia J3 are known, so they are held at their Table 2.2 values and the common scale
# that J1, J2, K12, C12 would share without the absorber is fixed by J4.
description: ptva_sun, design dyno + Table 2.2 pTVA, linear fit 2-50 Hz
model: baseline.yaml
dataset: ../../../datasets/ptva_sun.h5
plan: plan.yaml
points: all
bands: [2, 50]
parameters:
  - {path: shaft.stiffness, lower: 600 Nm/rad, upper: 2500 Nm/rad}
  - {path: shaft.damping, lower: 0.01 Nm s/rad, upper: 10 Nm s/rad, scale: log}
  - {path: rubber.stiffness, lower: 15 Nm/rad, upper: 150 Nm/rad}
  - {path: rubber.damping, lower: 0.01 Nm s/rad, upper: 3 Nm s/rad, scale: log}
  - {path: J1.inertia, lower: 0.03 kg m^2, upper: 0.15 kg m^2}
  - {path: J2.inertia, lower: 0.7 kg m^2, upper: 2.7 kg m^2}
objective:
  magnitude_db: 1
mode: linear
solver: {multistart: 3, seed: 1, threads: 2}
