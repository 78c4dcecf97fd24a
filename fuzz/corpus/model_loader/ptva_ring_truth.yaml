# Truth model of the synthetic ptva_ring campaign (input to `ttfit synth`): a copy of
# configs/models/ptva_ring.yaml (Table 2.2 model on the Table 2.1 experimental dyno). Hidden from the
# baseline: the as-built shaft stiffness (1295.7 vs the design 1195 Nm/rad) and the as-built
# dyno inertias (J1 0.07 incl. carrier and planets, J2 1.37 kg m^2). No fitting command reads
# this file.
# Ring pTVA (dissertation section 2.4, Table 2.2): carrier (with planets, in J1) on the drive
# side, sun gear grounded, absorber J4 on a rubber spring-damper from the free ring gear J3.
# G = R/(S+R) = 81/120 = 0.675.
model: ptva_ring
description: 2-DOF dyno with the ring pTVA (sun grounded), Table 2.2
nodes:
  J1: {inertia: 0.07 kg m^2}        # drive motor + carrier and planets
  J2: {inertia: 1.37 kg m^2}        # absorbing motor
  J3: {inertia: 0.004735 kg m^2}    # ring gear
  J4: {inertia: 0.008476 kg m^2}    # absorber (shaft collar)
elements:
  shaft:  {type: spring_damper, between: [J1, J2], stiffness: 1295.7 Nm/rad, damping: 1.58 Nm s/rad}
  gears:  {type: planetary, sun: ground, ring: J3, carrier: J1, sun_teeth: 39, ring_teeth: 81}
  rubber: {type: spring_damper, between: [J3, J4], stiffness: 99 Nm/rad, damping: 0.3 Nm s/rad}
excitation: {node: J1}
sensors:
  T_shaft: {torque_of: shaft}
ttfrf: {output: T_shaft}
