# Locked one-stage turbine damper in the test rig (tri-tone campaign): the model an engineer starts from.
# Damper values are the manufacturer's nominal ones (dissertation Table 3.1: K1 = 15 Nm/deg;
# Table 3.2: friction vs speed); rig values from the rig characterisation (section 3.4.5,
# Figure 3.8). The loss factor 0.22 across the damper lumps the springs' hysteresis in
# their cages and ATF shear that the rig shows at every speed. Chain: actuator, input u-joint, input spindle (T_in, S_in), input spindle shaft,
# device, output spindle shaft, output spindle (T_out, S_out), output u-joint, dyno + PI.
model: tritone_td_locked
description: one-stage TD, clutch locked, nominal damper values (Tables 3.1-3.2)
nodes:
  actuator:     {inertia: 0.05 kg m^2}     # torsional actuator and input coupling (a)
  in_spindle:   {inertia: 0.012 kg m^2}    # input spindle with torque meter (c)
  pump_turbine: {inertia: 0.26 kg m^2}     # cover, piston, pump, turbine and ATF, locked together
  hub:          {inertia: 0.012 kg m^2}    # damper output hub and turbine shaft
  out_spindle:  {inertia: 0.015 kg m^2}    # output spindle with torque meter (f)
  dyno:         {inertia: 1.5 kg m^2}      # absorbing dynamometer
elements:
  in_ujoint:    {type: spring, between: [actuator, in_spindle], stiffness: 12000 Nm/rad}    # (b)
  in_shaft:     {type: spring, between: [in_spindle, pump_turbine], stiffness: 40000 Nm/rad} # (d)
  damper:       {type: spring, between: [pump_turbine, hub], stiffness: 15 Nm/deg}
  damper_loss:  {type: structural_damper, across: damper, loss_factor: 0.22, reference: 70 Hz}
  damper_fric:  {type: friction, between: [pump_turbine, hub], slip_speed: 0.3 rad/s,
                 torque: {table: {speed: [0 rpm, 1000 rpm, 2000 rpm, 3000 rpm], torque: [2 Nm, 2 Nm, 3 Nm, 7 Nm]}}}
  out_shaft:    {type: spring, between: [hub, out_spindle], stiffness: 40000 Nm/rad}        # (e)
  out_ujoint:   {type: spring, between: [out_spindle, dyno], stiffness: 9500 Nm/rad}        # (g)
  dyno_control: {type: pi_speed_controller, node: dyno, kp: 8 Nm s/rad, ki: 80 Nm/rad}
excitation: {node: actuator}
sensors:
  T_in:  {torque_of: in_shaft}
  T_out: {torque_of: out_shaft}
  S_in:  {speed_of: in_spindle}
  S_out: {speed_of: out_spindle}
