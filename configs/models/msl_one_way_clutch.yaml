# Modelica.Mechanics.Rotational.Examples.OneWayClutch (MSL 4.0), the reference
# tests/reference/msl/OneWayClutch.csv. A driven inertia turning backwards at the start drives
# an inertia at rest through a one-way clutch (a clutch in parallel with a freewheel). Modelica's
# w_rel = flange_b.w - flange_a.w (out minus in) may not become negative; ours is port 0 minus
# port 1, so `between: [inertiaOut, inertiaIn]` carries Modelica's signs. The clutch's normal
# force is fn_max times a pulse of height 1, width 50 % of a 1.3 s period, from 0.3 s.
model: msl_one_way_clutch
description: Modelica.Mechanics.Rotational.Examples.OneWayClutch - sine-driven inertia, one-way clutch with a pulsed normal force, load inertia
nodes:
  inertiaIn: {inertia: 1 kg m^2, angle: 0 rad, speed: -0.5 rad/s}
  inertiaOut: {inertia: 1 kg m^2}
elements:
  sine: {type: torque_source, node: inertiaIn, tones: [{frequency: 3 Hz, amplitude: 10 Nm}]}
  oneWayClutch:
    type: one_way_clutch
    between: [inertiaOut, inertiaIn]
    mu: 0.5
    peak: 25
    cgeo: 1 m
    fn_max: 3 N
    engagement:   # engaged on [0.3, 0.95) s and [1.6, 2.25) s
      - {type: step, height: 1, start: 0.3 s}
      - {type: step, height: -1, start: 0.95 s}
      - {type: step, height: 1, start: 1.6 s}
      - {type: step, height: -1, start: 2.25 s}
