# Equal-peak tuning of the traditional TVA on the 2-DOF dyno (configs/models/tva_traditional.yaml,
# appendix A.1): its stiffness and damping that minimise the largest torque transmissibility
# over 2-60 Hz, for comparison with the sun pTVA it stands for (Table 2.3).
model: ../models/tva_traditional.yaml
parameters:
  - {path: tva.stiffness, lower: 50 Nm/rad, upper: 3000 Nm/rad, scale: log, tolerance: 5 %}
  - {path: tva.damping, lower: 0.05 Nm s/rad, upper: 30 Nm s/rad, scale: log, tolerance: 20 %}
objective:
  kind: peak
  band: [2 Hz, 60 Hz]
