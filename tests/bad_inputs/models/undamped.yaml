model: m
nodes:
  J1: {inertia: 1 kg m^2}
elements:
  spring: {type: spring, between: [J1, ground], stiffness: 39.47841760435743 Nm/rad}
excitation: {node: J1}
sensors:
  T: {torque_of: spring}
ttfrf: {output: T}
