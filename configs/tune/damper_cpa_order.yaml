# The locked two-stage damper with CPA (configs/campaigns/damper_cpa_locked/baseline.yaml, the
# nominal design): the CPA's tuning order that keeps its notch on the 4-cylinder firing order
# (order 2) across 1200-2000 rpm, at the test's 150 Nm mean and 30 Nm dynamic torque (friction
# and the CPA linearised by their describing functions there). The damper mode (10.8 Hz) must stay
# below 11.5 Hz, out of the band the firing order sweeps between 345 and 900 rpm.
model: ../campaigns/damper_cpa_locked/baseline.yaml
parameters:
  - {path: cpa.order, lower: 1.8, upper: 2.2, tolerance: 0.5 %}
points: {speeds: [1200 rpm, 1500 rpm, 1800 rpm, 2000 rpm], mean_torque: 150 Nm, amplitude: 30 Nm}
objective:
  kind: orders
  orders: [2]
constraints:
  - {mode_outside: [11.5 Hz, 30 Hz], max_zeta: 0.3}
