model: m
nodes:
  J1:
    inertia: 0.07 kg m^2
  J2:
    inertia: heavy
elements: {}
