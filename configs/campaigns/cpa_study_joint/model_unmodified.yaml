# The base model of the joint CPA-study calibration (calibrate.yaml): build A, the damper with
# CPA as built, nominal values (Table 3.1: arc spring 43 Nm/deg, straight spring 55 Nm/deg with
# 5 Nm friction, CPA design order 2) with the CPA's viscous damping as a table of speed (knots at
# the test speeds, all started at the nominal 0.002 Nm s/rad). The other builds are variants of
# this file: model_pinned_cpa.yaml (B), model_pinned_straight_spring.yaml (C) and
# model_pinned_damper.yaml (D).
model: cpa_study_unmodified
description: CPA study build A (unmodified), CPA damping as a table of speed, nominal values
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
                 damping: {table: {speed: [600 rpm, 1200 rpm, 1800 rpm, 2100 rpm],
                                   damping: [0.002 Nm s/rad, 0.002 Nm s/rad, 0.002 Nm s/rad, 0.002 Nm s/rad]}}}
  straight_spring: {type: spring, between: [turbine, hub], stiffness: 55 Nm/deg}
  straight_loss: {type: structural_damper, across: straight_spring, loss_factor: 0.02, reference: 70 Hz}
  straight_damping: {type: damper, between: [turbine, hub], damping: 0 Nm/rpm}
  straight_fric: {type: friction, between: [turbine, hub], torque: 5 Nm, slip_speed: 0.3 rad/s}
  out_shaft:    {type: spring, between: [hub, out_spindle], stiffness: 40000 Nm/rad}        # (e)
  out_ujoint:   {type: spring, between: [out_spindle, dyno], stiffness: 9500 Nm/rad}        # (g)
  dyno_control: {type: pi_speed_controller, node: dyno, kp: 8 Nm s/rad, ki: 80 Nm/rad}
excitation: {node: actuator}
sensors:
  T_in:  {torque_of: in_shaft}
  T_out: {torque_of: out_shaft}
  S_in:  {speed_of: in_spindle}
  S_out: {speed_of: out_spindle}
