# Truth model of the synthetic ptva_sun campaign (input to `ttfit synth`): a copy of
# configs/models/ptva_sun.yaml (Table 2.2 model on the Table 2.1 experimental dyno). Hidden from the
# baseline: the as-built shaft stiffness (1295.7 vs the design 1195 Nm/rad) and the as-built
# dyno inertias (J1 0.07 incl. carrier and planets, J2 1.37 kg m^2). No fitting command reads
# this file.
# Sun pTVA (dissertation section 2.4, Table 2.2): the planetary carrier (with planets, lumped
# into J1 = 0.07 kg m^2) on the drive side of the shaft, ring gear grounded, absorber J4 on a
# rubber spring-damper from the free sun gear J3. G = S/(S+R) = 39/120 = 0.325.
model: ptva_sun
description: 2-DOF dyno with the sun pTVA (ring grounded), Table 2.2
nodes:
  J1: {inertia: 0.07 kg m^2}        # drive motor + carrier and planets
  J2: {inertia: 1.37 kg m^2}        # absorbing motor
  J3: {inertia: 0.002073 kg m^2}    # sun gear
  J4: {inertia: 0.008476 kg m^2}    # absorber (shaft collar)
elements:
  shaft:  {type: spring_damper, between: [J1, J2], stiffness: 1295.7 Nm/rad, damping: 0.480 Nm s/rad}
  gears:  {type: planetary, sun: J3, ring: ground, carrier: J1, sun_teeth: 39, ring_teeth: 81}
  rubber: {type: spring_damper, between: [J3, J4], stiffness: 47.39 Nm/rad, damping: 0.2 Nm s/rad}
excitation: {node: J1}
sensors:
  T_shaft: {torque_of: shaft}
ttfrf: {output: T_shaft}
