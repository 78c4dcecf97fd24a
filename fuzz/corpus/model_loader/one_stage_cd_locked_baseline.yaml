# Locked one-stage conventional damper in the test rig: the model an engineer starts from.
# Manufacturer's nominal values (dissertation Table 3.1): K1 = 3 Nm/deg; its friction is "TBD",
# so the generic nominal speed-friction table (Table 3.2) is the starting guess; viscous
# damping is not a design value (0 Nm/rpm, to be fitted). Rig as in one_stage_td_locked.
model: one_stage_cd_locked
description: one-stage CD, clutch locked, nominal damper values (Table 3.1)
nodes:
  actuator:     {inertia: 0.05 kg m^2}     # torsional actuator and input coupling (a)
  in_spindle:   {inertia: 0.012 kg m^2}    # input spindle with torque meter (c)
  cover_pump:   {inertia: 0.31 kg m^2}     # cover, piston and pump, locked together (damper input)
  turbine_hub:  {inertia: 0.17 kg m^2}     # turbine (downstream of the damper), output hub, turbine shaft
  out_spindle:  {inertia: 0.015 kg m^2}    # output spindle with torque meter (f)
  dyno:         {inertia: 1.5 kg m^2}      # absorbing dynamometer
elements:
  in_ujoint:    {type: spring, between: [actuator, in_spindle], stiffness: 12000 Nm/rad}    # (b)
  in_shaft:     {type: spring, between: [in_spindle, cover_pump], stiffness: 40000 Nm/rad}  # (d)
  damper:       {type: spring, between: [cover_pump, turbine_hub], stiffness: 3 Nm/deg}
  damper_loss:  {type: structural_damper, across: damper, loss_factor: 0.02, reference: 70 Hz}
  damper_damping: {type: damper, between: [cover_pump, turbine_hub], damping: 0 Nm/rpm}     # not a design value (to be fitted)
  damper_fric:  {type: friction, between: [cover_pump, turbine_hub], slip_speed: 0.3 rad/s,
                 torque: {table: {speed: [0 rpm, 1000 rpm, 2000 rpm, 3000 rpm], torque: [2 Nm, 2 Nm, 3 Nm, 7 Nm]}}}   # Table 3.2 (Table 3.1: TBD)
  out_shaft:    {type: spring, between: [turbine_hub, out_spindle], stiffness: 40000 Nm/rad} # (e)
  out_ujoint:   {type: spring, between: [out_spindle, dyno], stiffness: 9500 Nm/rad}        # (g)
  dyno_control: {type: pi_speed_controller, node: dyno, kp: 8 Nm s/rad, ki: 80 Nm/rad}
excitation: {node: actuator}
sensors:
  T_in:  {torque_of: in_shaft}
  T_out: {torque_of: out_shaft}
  S_in:  {speed_of: in_spindle}
  S_out: {speed_of: out_spindle}
