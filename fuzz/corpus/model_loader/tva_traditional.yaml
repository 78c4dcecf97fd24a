# Traditional torsional vibration absorber on the 2-DOF dynamometer (dissertation appendix
# A.1, Figure A.1): absorber inertia J3 on a spring-damper branch from J1. Absorber values are
# the equivalent TVA of the sun pTVA (Table 2.3).
model: tva_traditional
description: 2-DOF dyno with a traditional TVA on J1 (appendix A.1)
nodes:
  J1: {inertia: 0.07 kg m^2}
  J2: {inertia: 1.37 kg m^2}
  J3: {inertia: 0.0802 kg m^2}    # absorber inertia
elements:
  shaft: {type: spring_damper, between: [J1, J2], stiffness: 1295.7 Nm/rad, damping: 0.48 Nm s/rad}
  tva:   {type: spring_damper, between: [J1, J3], stiffness: 456 Nm/rad, damping: 2 Nm s/rad}
excitation: {node: J1}
sensors:
  T_shaft: {torque_of: shaft}
ttfrf: {output: T_shaft}
