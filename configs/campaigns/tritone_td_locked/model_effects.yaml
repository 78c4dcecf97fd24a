# Locked one-stage turbine damper in the test rig, with the effect CLASSES the rig is known to
# have beyond the nominal model (written for calibrate_effects.yaml of the tri-tone campaign): viscous ATF damping across
# the damper (`atf_damping`, start 0.01 Nm/rpm: the baseline has none) and a friction table with
# one knot per test speed (750/1250/1500/2000 rpm), started from the baseline table interpolated
# at those speeds (2, 2.25, 2.5, 3 Nm). Every other value is the baseline's (baseline.yaml).
# Nothing here is taken from the truth model.
model: tritone_td_locked
description: one-stage TD, clutch locked, nominal values plus ATF damping and a per-test-speed friction table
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
  atf_damping:  {type: damper, between: [pump_turbine, hub], damping: 0.01 Nm/rpm}
  damper_fric:  {type: friction, between: [pump_turbine, hub], slip_speed: 0.3 rad/s,
                 torque: {table: {speed: [750 rpm, 1250 rpm, 1500 rpm, 2000 rpm], torque: [2 Nm, 2.25 Nm, 2.5 Nm, 3 Nm]}}}
  out_shaft:    {type: spring, between: [hub, out_spindle], stiffness: 40000 Nm/rad}        # (e)
  out_ujoint:   {type: spring, between: [out_spindle, dyno], stiffness: 9500 Nm/rad}        # (g)
  dyno_control: {type: pi_speed_controller, node: dyno, kp: 8 Nm s/rad, ki: 80 Nm/rad}
excitation: {node: actuator}
sensors:
  T_in:  {torque_of: in_shaft}
  T_out: {torque_of: out_shaft}
  S_in:  {speed_of: in_spindle}
  S_out: {speed_of: out_spindle}
