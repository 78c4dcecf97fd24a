model: m
nodes:
  J1: {inertia: 0.07 kg m^2}
  J2: {inertia: 1.37 kg m^2}
elements:
  lock: {type: clutch, between: [J1, J2], mu: 0.3, peak: 0.5, fn_max: 1 kN}
  drive: {type: torque_source, node: J1, tones: [{frequency: 5 Hz, amplitude: 1 Nm}]}
