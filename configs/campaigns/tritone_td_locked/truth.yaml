# Truth model of the synthetic tri-tone campaign tritone_td_locked (input to `ttfit synth`):
# the locked one-stage turbine damper of one_stage_td_locked in the same rig, tested with three
# tones per record. Strong speed-dependent friction (1 -> 6 Nm from 750 to 2000 rpm, knots at
# the test speeds), so the resonant tone of a record keeps the friction slipping for the two
# others; the rig's lightly damped modes (input u-joint ~78 Hz, output shaft ~98 Hz) sit
# among the tones. No fitting command reads this file.
# hidden_effects:
#   - speed-dependent friction (damper_fric.torque 1/2.5/4/6 Nm at 750/1250/1500/2000 rpm)
#   - ATF damping 0.05 Nm/rpm across the damper (atf_damping)
#   - stiffness 17 Nm/deg instead of the nominal 15 Nm/deg
model: tritone_td_locked
description: one-stage TD, clutch locked, tri-tone test, truth with strong speed friction and ATF damping
nodes:
  actuator:     {inertia: 0.05 kg m^2}
  in_spindle:   {inertia: 0.012 kg m^2}
  pump_turbine: {inertia: 0.26 kg m^2}   # cover, piston, pump, turbine and ATF, locked
  hub:          {inertia: 0.012 kg m^2}
  out_spindle:  {inertia: 0.015 kg m^2}
  dyno:         {inertia: 1.5 kg m^2}
elements:
  in_ujoint:    {type: spring, between: [actuator, in_spindle], stiffness: 12000 Nm/rad}
  in_shaft:     {type: spring, between: [in_spindle, pump_turbine], stiffness: 40000 Nm/rad}
  damper:       {type: spring, between: [pump_turbine, hub], stiffness: 17 Nm/deg}
  damper_loss:  {type: structural_damper, across: damper, loss_factor: 0.22, reference: 70 Hz}
  atf_damping:  {type: damper, between: [pump_turbine, hub], damping: 0.05 Nm/rpm}
  damper_fric:  {type: friction, between: [pump_turbine, hub], slip_speed: 0.3 rad/s,
                 torque: {table: {speed: [750 rpm, 1250 rpm, 1500 rpm, 2000 rpm], torque: [1 Nm, 2.5 Nm, 4 Nm, 6 Nm]}}}
  out_shaft:    {type: spring, between: [hub, out_spindle], stiffness: 40000 Nm/rad}
  out_ujoint:   {type: spring, between: [out_spindle, dyno], stiffness: 9500 Nm/rad}
  dyno_control: {type: pi_speed_controller, node: dyno, kp: 8 Nm s/rad, ki: 80 Nm/rad}
excitation: {node: actuator}
sensors:
  T_in:  {torque_of: in_shaft}
  T_out: {torque_of: out_shaft}
  S_in:  {speed_of: in_spindle}
  S_out: {speed_of: out_spindle}
