# Modelica.Mechanics.Rotational.Examples.CoupledClutches (MSL 4.0), the reference
# tests/reference/msl/CoupledClutches.csv. Four inertias in a chain joined by three clutches;
# J1 starts at 10 rad/s, driven by a 5 Hz sine torque. Clutch 1 is engaged by
# sin(2 pi 0.2 Hz t + pi/2) (it opens at 1.25 s), clutch 2 from 0.4 s, clutch 3 from 0.9 s.
# Modelica's w_rel = flange_b.w - flange_a.w with flange_a on the driving side; ours is port 0
# minus port 1, so `between: [J(k+1), Jk]` carries Modelica's signs (and its mode codes: 1
# forward, 0 stuck, -1 backward, 2 free).
model: msl_coupled_clutches
description: Modelica.Mechanics.Rotational.Examples.CoupledClutches - four inertias, three clutches engaging in turn
nodes:
  J1: {inertia: 1 kg m^2, angle: 0 rad, speed: 10 rad/s}
  J2: {inertia: 1 kg m^2}
  J3: {inertia: 1 kg m^2}
  J4: {inertia: 1 kg m^2}
elements:
  torque: {type: torque_source, node: J1, tones: [{frequency: 5 Hz, amplitude: 10 Nm}]}
  clutch1:
    type: clutch
    between: [J2, J1]
    mu: 0.5
    peak: 1.1
    fn_max: 20 N
    engagement: [{type: sine, amplitude: 1, frequency: 0.2 Hz, phase: 90 deg}]
  clutch2:
    type: clutch
    between: [J3, J2]
    mu: 0.5
    peak: 1.1
    fn_max: 20 N
    engagement: [{type: step, height: 1, start: 0.4 s}]
  clutch3:
    type: clutch
    between: [J4, J3]
    mu: 0.5
    peak: 1.1
    fn_max: 20 N
    engagement: [{type: step, height: 1, start: 0.9 s}]
