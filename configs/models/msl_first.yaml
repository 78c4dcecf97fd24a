# Modelica.Mechanics.Rotational.Examples.First (MSL 4.0), the reference tests/reference/msl/First.csv.
# Sign convention: our links act with tau = k (phi_port0 - phi_port1), Modelica's with
# tau = c (flange_b.phi - flange_a.phi), so `between: [flange_b, flange_a]` reproduces the
# Modelica element exactly, and its phi_rel / w_rel / tau signals carry Modelica's sign.
# In First the damper's flange_a is inertia2, its flange_b the fixed housing, so
# damper.phi_rel = ground - inertia2.
model: msl_first
description: Modelica.Mechanics.Rotational.Examples.First - motor, gear 10, bearing damper, spring, load
nodes:
  inertia1: {inertia: 0.1 kg m^2}   # motor, Jmotor
  inertia2: {inertia: 2 kg m^2}     # gear output, phi and w fixed at 0
  inertia3: {inertia: 2 kg m^2}     # load, Jload
elements:
  torque:    {type: torque_source, node: inertia1, tones: [{frequency: 5 Hz, amplitude: 10 Nm}]}   # sine, reacts on ground
  idealGear: {type: gear, between: [inertia1, inertia2], ratio: 10}                              # inertia1.phi = 10 inertia2.phi
  damper:    {type: damper, between: [ground, inertia2], damping: 10 Nm s/rad}                   # bearing: flange_b fixed, flange_a inertia2
  spring:    {type: spring, between: [inertia3, inertia2], stiffness: 1e4 Nm/rad}                # flange_a inertia2, flange_b inertia3
sensors:
  T_spring: {torque_of: spring}
  S_load: {speed_of: inertia3}
