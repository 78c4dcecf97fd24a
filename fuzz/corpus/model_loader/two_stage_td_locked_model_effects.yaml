# Locked two-stage turbine damper in the test rig, with the effect CLASSES the rig is known to
# have beyond the nominal model (written for calibrate_effects.yaml): viscous ATF damping across
# the whole damper (`atf_damping`, pump/turbine -> hub, start 0.01 Nm/rpm: the baseline has none)
# and a stage-2 friction table with one knot per test speed (500/1000/1500/2000 rpm), started
# from the baseline table interpolated at those speeds (2, 2, 2.5, 3 Nm). Every other value is
# the baseline's; nothing here is taken from the truth model.
# Manufacturer's nominal values (dissertation Table 3.1): K1 = 85 Nm/deg, K2 = 28 Nm/deg,
# f1 = 17 Nm (Belleville washer), f2 = Table 3.2 (friction vs speed); no ATF damping.
# Stage 2 bottoms out at 8 deg (the knee of Figure 3.4). Rig as in one_stage_td_locked.
model: two_stage_td_locked
description: two-stage TD, clutch locked, nominal values plus ATF damping and a per-test-speed stage-2 friction table
nodes:
  actuator:     {inertia: 0.05 kg m^2}     # torsional actuator and input coupling (a)
  in_spindle:   {inertia: 0.012 kg m^2}    # input spindle with torque meter (c)
  pump_turbine: {inertia: 0.28 kg m^2}     # cover, piston, pump, turbine, stage-1 cage, ATF, locked together
  plate:        {inertia: 0.01 kg m^2}     # intermediate plate between the two spring stages
  hub:          {inertia: 0.012 kg m^2}    # damper output hub and turbine shaft
  out_spindle:  {inertia: 0.015 kg m^2}    # output spindle with torque meter (f)
  dyno:         {inertia: 1.5 kg m^2}      # absorbing dynamometer
elements:
  in_ujoint:    {type: spring, between: [actuator, in_spindle], stiffness: 12000 Nm/rad}    # (b)
  in_shaft:     {type: spring, between: [in_spindle, pump_turbine], stiffness: 40000 Nm/rad} # (d)
  stage1:       {type: spring, between: [pump_turbine, plate], stiffness: 85 Nm/deg}
  stage1_loss:  {type: structural_damper, across: stage1, loss_factor: 0.02, reference: 70 Hz}  # ~0.02 Nm/rpm (Table 3.9 damping 1)
  stage1_fric:  {type: friction, between: [pump_turbine, plate], torque: 17 Nm, slip_speed: 0.3 rad/s}   # Belleville washer
  stage2:       {type: staged_spring, between: [plate, hub], stiffness: [28 Nm/deg],
                 stop: {angle: 8 deg, stiffness: 2000 Nm/deg}}
  stage2_loss:  {type: damper, between: [plate, hub], damping: 0.0728 Nm s/rad}   # eq. 3.3: 0.02 * 28 Nm/deg / 439.6 rad/s
  stage2_fric:  {type: friction, between: [plate, hub], slip_speed: 0.3 rad/s,
                 torque: {table: {speed: [500 rpm, 1000 rpm, 1500 rpm, 2000 rpm], torque: [2 Nm, 2 Nm, 2.5 Nm, 3 Nm]}}}
  atf_damping:  {type: damper, between: [pump_turbine, hub], damping: 0.01 Nm/rpm}
  out_shaft:    {type: spring, between: [hub, out_spindle], stiffness: 40000 Nm/rad}        # (e)
  out_ujoint:   {type: spring, between: [out_spindle, dyno], stiffness: 9500 Nm/rad}        # (g)
  dyno_control: {type: pi_speed_controller, node: dyno, kp: 8 Nm s/rad, ki: 80 Nm/rad}
excitation: {node: actuator}
sensors:
  T_in:  {torque_of: in_shaft}
  T_out: {torque_of: out_shaft}
  S_in:  {speed_of: in_spindle}
  S_out: {speed_of: out_spindle}
