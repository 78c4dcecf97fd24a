# Isolation of the locked two-stage damper with CPA (configs/campaigns/damper_cpa_locked/baseline.yaml,
# the nominal design): arc-spring and straight-spring stiffness and the straight spring's friction
# that minimise
# the largest torque transmissibility over 20-70 Hz (the firing order 2 from 600 to 2100 rpm) at
# the four test speeds, at 150 Nm mean and 30 Nm dynamic torque (friction and the CPA linearised
# by their describing functions there), with the damper mode kept below 11.5 Hz (out of
# 11.5-20 Hz). The arc spring's lower bound stands for its torque capacity (150 Nm mean within
# its travel).
model: ../campaigns/damper_cpa_locked/baseline.yaml
parameters:
  - {path: arc_spring.stiffness, lower: 20 Nm/deg, upper: 60 Nm/deg, tolerance: 5 %}
  - {path: straight_spring.stiffness, lower: 30 Nm/deg, upper: 90 Nm/deg, tolerance: 5 %}
  - {path: straight_fric.torque, lower: 0.5 Nm, upper: 40 Nm, scale: log, tolerance: 20 %}
points: {speeds: [1200 rpm, 1500 rpm, 1800 rpm, 2000 rpm], mean_torque: 150 Nm, amplitude: 30 Nm}
objective:
  kind: peak
  band: [20 Hz, 70 Hz]
  resolution: 200
constraints:
  - {mode_outside: [11.5 Hz, 20 Hz], max_zeta: 0.3}
confirm:
  plan: plans/damper_isolation.yaml
