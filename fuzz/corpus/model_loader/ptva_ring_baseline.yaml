# ptva_ring baseline: the Table 2.2 ring pTVA (sun grounded) model on the design dyno of Table 2.1
# (K12 1195 Nm/rad, J1 = 0.067 + 0.003191 carrier and planets = 0.0702 kg m^2, J2 1.34 kg m^2);
# gear, absorber and shaft damping values as Table 2.2.
# Ring pTVA (dissertation section 2.4, Table 2.2): carrier (with planets, in J1) on the drive
# side, sun gear grounded, absorber J4 on a rubber spring-damper from the free ring gear J3.
# G = R/(S+R) = 81/120 = 0.675.
model: ptva_ring
description: 2-DOF dyno with the ring pTVA (sun grounded), Table 2.2 on the design dyno (Table 2.1)
nodes:
  J1: {inertia: 0.0702 kg m^2}        # drive motor + carrier and planets
  J2: {inertia: 1.34 kg m^2}        # absorbing motor
  J3: {inertia: 0.004735 kg m^2}    # ring gear
  J4: {inertia: 0.008476 kg m^2}    # absorber (shaft collar)
elements:
  shaft:  {type: spring_damper, between: [J1, J2], stiffness: 1195 Nm/rad, damping: 1.58 Nm s/rad}
  gears:  {type: planetary, sun: ground, ring: J3, carrier: J1, sun_teeth: 39, ring_teeth: 81}
  rubber: {type: spring_damper, between: [J3, J4], stiffness: 99 Nm/rad, damping: 0.3 Nm s/rad}
excitation: {node: J1}
sensors:
  T_shaft: {torque_of: shaft}
ttfrf: {output: T_shaft}
