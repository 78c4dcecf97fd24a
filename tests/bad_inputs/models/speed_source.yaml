model: m
nodes:
  J1: {inertia: 0.07 kg m^2}
  J2: {inertia: 1.37 kg m^2}
elements:
  shaft: {type: spring_damper, between: [J1, J2], stiffness: 1295.7 Nm/rad, damping: 0.18 Nm s/rad}
  motor: {type: speed_source, node: J2, bandwidth: 200 Hz}
excitation: {node: J1}
sensors:
  T_shaft: {torque_of: shaft}
ttfrf: {output: T_shaft}
