# Equal-peak tuning of the sun pTVA (configs/models/ptva_sun.yaml, chapter 2): the rubber's
# stiffness and damping that minimise the largest torque transmissibility over 2-60 Hz on the
# 2-DOF dyno. The dissertation tuned the rubber by hand (simulating until two similar peaks
# showed, section 2.6); eq. 2.12's fixed-point ratio is compared in docs/tune_format.md.
model: ../models/ptva_sun.yaml
parameters:
  - {path: rubber.stiffness, lower: 10 Nm/rad, upper: 500 Nm/rad, scale: log, tolerance: 5 %}
  - {path: rubber.damping, lower: 0.01 Nm s/rad, upper: 5 Nm s/rad, scale: log, tolerance: 20 %}
objective:
  kind: peak
  band: [2 Hz, 60 Hz]
confirm:
  plan: plans/ptva_sun.yaml
