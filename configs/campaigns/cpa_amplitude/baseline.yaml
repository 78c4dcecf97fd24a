# The model an engineer starts from for the cpa_amplitude campaign: the pinned-damper build
# with a viscous CPA whose damping is a table of speed (the effect class cpa_pinned_damper's
# diagnosis found), design order 2, nominal 0.002 Nm s/rad at both test speeds; no friction.
model: cpa_amplitude
description: CPA study build D (damper pinned), viscous CPA (no friction)
nodes:
  actuator:     {inertia: 0.05 kg m^2}     # torsional actuator and input coupling (a)
  in_spindle:   {inertia: 0.012 kg m^2}    # input spindle with torque meter (c)
  pump:         {inertia: 0.22 kg m^2}     # cover, piston, pump, locked together
  turbine:      {inertia: 0.09 kg m^2}     # turbine with intermediate plate (CPA host)
  hub:          {inertia: 0.012 kg m^2}    # damper output hub and turbine shaft
  out_spindle:  {inertia: 0.015 kg m^2}    # output spindle with torque meter (f)
  dyno:         {inertia: 1.5 kg m^2}      # absorbing dynamometer
elements:
  in_ujoint:    {type: spring, between: [actuator, in_spindle], stiffness: 12000 Nm/rad}    # (b)
  in_shaft:     {type: spring, between: [in_spindle, pump], stiffness: 40000 Nm/rad}        # (d)
  arc_spring:   {type: spring, between: [pump, turbine], stiffness: 43 Nm/deg}
  arc_loss:     {type: structural_damper, across: arc_spring, loss_factor: 0.02, reference: 70 Hz}
  cpa:          {type: cpa, host: turbine, mass: 0.3 kg, count: 4, pivot_radius: 80 mm, order: 2,
                 damping: {table: {speed: [1200 rpm, 1800 rpm], damping: [0.002 Nm s/rad, 0.002 Nm s/rad]}}}
  straight_spring: {type: spring, between: [turbine, hub], stiffness: 55 Nm/deg}
  straight_loss: {type: structural_damper, across: straight_spring, loss_factor: 0.02, reference: 70 Hz}
  straight_damping: {type: damper, between: [turbine, hub], damping: 0 Nm/rpm}
  straight_fric: {type: friction, between: [turbine, hub], torque: 5 Nm, slip_speed: 0.3 rad/s}
  out_shaft:    {type: spring, between: [hub, out_spindle], stiffness: 40000 Nm/rad}        # (e)
  out_ujoint:   {type: spring, between: [out_spindle, dyno], stiffness: 9500 Nm/rad}        # (g)
  dyno_control: {type: pi_speed_controller, node: dyno, kp: 8 Nm s/rad, ki: 80 Nm/rad}
pinned: [arc_spring, straight_spring]   # build D: pump, turbine and hub turn as one
excitation: {node: actuator}
sensors:
  T_in:  {torque_of: in_shaft}
  T_out: {torque_of: out_shaft}
  S_in:  {speed_of: in_spindle}
  S_out: {speed_of: out_spindle}
