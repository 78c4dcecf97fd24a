# Truth model of the synthetic damper_cpa_locked campaign (input to `ttfit synth`).
# Two-stage damper with CPA (dissertation Fig 3.3C): arc spring pump -> turbine, 2nd-order CPA
# (4 x 0.3 kg at 80 mm) on the turbine / intermediate plate, straight spring turbine -> hub.
# Same rig as one_stage_td_locked (Figure 3.8). Tuned values (Table 3.9): straight spring
# 55 Nm/deg, damping 2 = 0.04 Nm/rpm, friction 2 = 2 Nm; measured tuning order 1.935
# (Table 3.7: 1.928-1.960; design order 2).
# Hidden from the baseline:
#  1. arc-spring stiffening with speed (section 3.5.3, [70]): the nominal 43 Nm/deg arc spring
#     is split into a free part (arc_spring, 63 Nm/deg) and a part that sticks (arc_stick,
#     135.5 Nm/deg; in series 43.0 Nm/deg) under a friction that grows with the centrifugal
#     load ~ speed^2 (arc_stick_fric, 50 Nm at 1000 rpm); the guide friction of the whole arc
#     (arc_guide_fric) gives its hysteresis damping. Its 1800/2000 rpm knots (38/37 Nm; the
#     describing-function design had 30/33 Nm) are tuned on the time-domain virtual test: the
#     stick-slip there damps less than the describing function predicts (ttfit synth gave
#     zeta 0.068/0.090 at 30/33 Nm vs test 0.111/0.119; the damping rises steeply with this
#     friction, 0.055 at 22 Nm, 0.143 at 40 Nm at 1800 rpm). At 1200 rpm the stickable part still slips
#     partly; from 1500 rpm on it is stuck and the arc acts as ~63 Nm/deg, so the damper mode
#     sits at 12.4-12.5 Hz instead of the nominal model's 11.9 Hz.
#  2. CPA viscous damping vs speed: Tables 5.2-5.4 final column.
# No fitting command reads this file.
model: damper_cpa_locked
description: damper with CPA, clutch locked, truth with sticking arc spring and CPA damping table
nodes:
  actuator:     {inertia: 0.05 kg m^2}     # torsional actuator and input coupling (a)
  in_spindle:   {inertia: 0.012 kg m^2}    # input spindle with torque meter (c)
  pump:         {inertia: 0.22 kg m^2}     # cover, piston and pump, locked together
  arc_mid:      {inertia: 0.004 kg m^2}    # hidden: the arc spring's coils between the free and the sticking part
  turbine:      {inertia: 0.09 kg m^2}     # turbine with the intermediate plate (CPA host)
  hub:          {inertia: 0.012 kg m^2}    # damper output hub and turbine shaft
  out_spindle:  {inertia: 0.015 kg m^2}    # output spindle with torque meter (f)
  dyno:         {inertia: 1.5 kg m^2}      # absorbing dynamometer
elements:
  in_ujoint:    {type: spring, between: [actuator, in_spindle], stiffness: 12000 Nm/rad}
  in_shaft:     {type: spring, between: [in_spindle, pump], stiffness: 40000 Nm/rad}
  arc_spring:   {type: spring, between: [pump, arc_mid], stiffness: 63 Nm/deg}      # free part of the arc
  arc_loss:     {type: structural_damper, across: arc_spring, loss_factor: 0.02, reference: 70 Hz}
  arc_stick:    {type: spring, between: [arc_mid, turbine], stiffness: 135.5 Nm/deg}  # hidden: part that sticks
  arc_stick_loss: {type: structural_damper, across: arc_stick, loss_factor: 0.02, reference: 70 Hz}
  arc_stick_fric: {type: friction, between: [arc_mid, turbine], slip_speed: 0.3 rad/s,   # hidden: sticking, ~ speed^2
                 torque: {table: {speed: [0 rpm, 1000 rpm, 1200 rpm, 1500 rpm, 1800 rpm, 2000 rpm, 3000 rpm], torque: [0 Nm, 50 Nm, 72 Nm, 112 Nm, 162 Nm, 200 Nm, 450 Nm]}}}
  arc_guide_fric: {type: friction, between: [pump, turbine], slip_speed: 0.3 rad/s,     # hidden: arc guide hysteresis
                 torque: {table: {speed: [0 rpm, 1000 rpm, 1200 rpm, 1500 rpm, 1800 rpm, 2000 rpm, 3000 rpm], torque: [0 Nm, 10 Nm, 14 Nm, 23 Nm, 38 Nm, 37 Nm, 50 Nm]}}}
  cpa:          {type: cpa,   # hidden: damping table of Tables 5.2-5.4 (final column)
                host: turbine, mass: 0.3 kg, count: 4, pivot_radius: 80 mm, order: 1.935,
                 damping: {table: {speed: [600 rpm, 900 rpm, 1200 rpm, 1500 rpm, 1800 rpm, 2100 rpm], damping: [0.001 Nm s/rad, 0.002 Nm s/rad, 0.003 Nm s/rad, 0.003 Nm s/rad, 0.002 Nm s/rad, 0.003 Nm s/rad]}}}
  straight_spring: {type: spring, between: [turbine, hub], stiffness: 55 Nm/deg}
  straight_loss: {type: structural_damper, across: straight_spring, loss_factor: 0.02, reference: 70 Hz}
  straight_damping: {type: damper, between: [turbine, hub], damping: 0.04 Nm/rpm}
  straight_fric: {type: friction, between: [turbine, hub], torque: 2 Nm, slip_speed: 0.3 rad/s}
  out_shaft:    {type: spring, between: [hub, out_spindle], stiffness: 40000 Nm/rad}
  out_ujoint:   {type: spring, between: [out_spindle, dyno], stiffness: 9500 Nm/rad}
  dyno_control: {type: pi_speed_controller, node: dyno, kp: 8 Nm s/rad, ki: 80 Nm/rad}
excitation: {node: actuator}
sensors:
  T_in:  {torque_of: in_shaft}
  T_out: {torque_of: out_shaft}
  S_in:  {speed_of: in_spindle}
  S_out: {speed_of: out_spindle}
