# Truth model of the synthetic two_stage_td_locked campaign (input to `ttfit synth`).
# Two-stage turbine damper (dissertation Fig 3.3B): outer stage 1 (pump/turbine -> intermediate
# plate) with the Belleville washer friction, inner stage 2 (plate -> hub) in series
# (k_eq = (1/k1 + 1/k2)^-1, eq. 3.1), whose stop (stage 2 bottoms out at 8 deg, 264 Nm in the
# truth) is the knee of the composite curve (Figure 3.4): beyond it only stage 1 remains. At
# 150 Nm mean +- ~60 Nm resonant damper torque the damper works below the knee (4.5 +- 1.9 deg).
# Tuned values of Table 3.9: 77 / 33 Nm/deg, friction 1 = 12 Nm (Belleville washer), damping 1
# ~0.02 Nm/rpm = structural loss (eq. 3.3). The pump/turbine inertia (0.28 kg m^2, larger than
# the one-stage TD's 0.205) puts the damper mode at the test's 10.6-10.9 Hz.
# Hidden from the baseline: speed-dependent friction on stage 2 of Table 3.10 (two-stage
# column; the baseline has the nominal Table 3.2) and the extra ATF damping of 0.3 Nm/rpm
# (Table 3.9 damping 2, section 3.6), placed across the whole damper (pump/turbine -> hub) as in
# one_stage_td_locked.
# Same rig as one_stage_td_locked (Figure 3.8). No fitting command reads this file.
model: two_stage_td_locked
description: two-stage TD, clutch locked, truth with Table 3.10 friction and 0.3 Nm/rpm ATF damping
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
  stage1:       {type: spring, between: [pump_turbine, plate], stiffness: 77 Nm/deg}
  stage1_loss:  {type: structural_damper, across: stage1, loss_factor: 0.02, reference: 70 Hz}  # ~0.02 Nm/rpm (Table 3.9 damping 1)
  stage1_fric:  {type: friction, between: [pump_turbine, plate], torque: 12 Nm, slip_speed: 0.3 rad/s}   # Belleville washer
  stage2:       {type: staged_spring, between: [plate, hub], stiffness: [33 Nm/deg],
                 stop: {angle: 8 deg, stiffness: 2000 Nm/deg}}
  stage2_loss:  {type: damper, between: [plate, hub], damping: 0.0858 Nm s/rad}   # eq. 3.3: 0.02 * 33 Nm/deg / 439.6 rad/s
  stage2_fric:  {type: friction, between: [plate, hub], slip_speed: 0.3 rad/s,
                 torque: {table: {speed: [0 rpm, 500 rpm, 1000 rpm, 1500 rpm, 2000 rpm, 3000 rpm], torque: [0.35 Nm, 0.35 Nm, 1 Nm, 2 Nm, 3 Nm, 6.5 Nm]}}}
  atf_damping:  {type: damper, between: [pump_turbine, hub], damping: 0.3 Nm/rpm}   # hidden: ATF damping across the damper
  out_shaft:    {type: spring, between: [hub, out_spindle], stiffness: 40000 Nm/rad}        # (e)
  out_ujoint:   {type: spring, between: [out_spindle, dyno], stiffness: 9500 Nm/rad}        # (g)
  dyno_control: {type: pi_speed_controller, node: dyno, kp: 8 Nm s/rad, ki: 80 Nm/rad}
excitation: {node: actuator}
sensors:
  T_in:  {torque_of: in_shaft}
  T_out: {torque_of: out_shaft}
  S_in:  {speed_of: in_spindle}
  S_out: {speed_of: out_spindle}
