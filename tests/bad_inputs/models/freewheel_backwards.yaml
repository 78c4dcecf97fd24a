model: m
nodes:
  J1: {inertia: 0.07 kg m^2, speed: -2 rad/s}
elements:
  fw: {type: one_way_clutch, between: [J1, ground], mu: 0.3, fn_max: 10 N}
  drive: {type: torque_source, node: J1, tones: [{frequency: 5 Hz, amplitude: 1 Nm}]}
