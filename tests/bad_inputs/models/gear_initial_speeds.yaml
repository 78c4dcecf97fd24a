# Initial speeds that a gear forbids: with ratio 3, B turns at a third of A's speed, not A's.
model: gear_initial_speeds
nodes:
  A: {inertia: 0.02 kg m^2, speed: 300 rpm}
  B: {inertia: 0.3 kg m^2, speed: 300 rpm}
elements:
  g: {type: gear, between: [A, B], ratio: 3}
  brake: {type: damper, between: [B, ground], damping: 1 Nm s/rad}
