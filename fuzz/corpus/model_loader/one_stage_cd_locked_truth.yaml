# Truth model of the synthetic one_stage_cd_locked campaign (input to `ttfit synth`).
# Soft, high-friction one-stage conventional damper (dissertation Fig 3.3D; turbine downstream
# of the damper) in the rig of one_stage_td_locked. Tuned values (Tables 3.9-3.10): 4.5 Nm/deg,
# 0.2 Nm/rpm, friction vs speed of Table 3.10.
# Hidden from the baseline: stiffening with speed (Table 3.8: test fn 4.75 -> 7.19 Hz, the
# dissertation's unsolved case; hypothesis of section 3.5.4: springs that stick). The 4.5 Nm/deg
# spring set is split into a free part (damper, 11 Nm/deg) and two segments that stick one after
# the other as speed rises (coils nearer the outer guide stick first): damper_stick (13.75
# Nm/deg, stick_fric) and damper_stick2 (17 Nm/deg, stick_fric2); in series 4.5 Nm/deg.
# 750 rpm: all free (4.8 Hz). 1200 rpm: both slip partly (much hysteresis damping, 4.9 Hz).
# 1500 rpm: the first segment is stuck, the second slips under 9.5 Nm (11 and 17 Nm/deg in
# series, 6.7 Nm/deg: 5.7 Hz, heavily damped). 2000 rpm: nearly all stuck (~11 Nm/deg, 7.0 Hz).
# Why two segments: with one sticking segment the time-domain stick-slip at 1500 rpm gives two
# equal bumps at the free (5.0 Hz) and the stuck (6.7 Hz) frequency with a flat plateau between,
# and the peak jumps from one to the other between 14.5 and 15.5 Nm (the test's 5.85 Hz is not
# reachable); the describing function instead predicted one peak moving smoothly.
# No fitting command reads this file.
model: one_stage_cd_locked
description: one-stage CD, clutch locked, truth with a spring part that sticks as speed rises
nodes:
  actuator:     {inertia: 0.05 kg m^2}     # torsional actuator and input coupling (a)
  in_spindle:   {inertia: 0.012 kg m^2}    # input spindle with torque meter (c)
  cover_pump:   {inertia: 0.31 kg m^2}     # cover, piston and pump, locked together (damper input)
  spring_mid:   {inertia: 0.002 kg m^2}    # hidden: coils between the free and the sticking part of the springs
  stick_mid:    {inertia: 0.002 kg m^2}    # hidden: coils between the two sticking segments
  turbine_hub:  {inertia: 0.17 kg m^2}     # turbine (downstream of the damper), output hub, turbine shaft
  out_spindle:  {inertia: 0.015 kg m^2}    # output spindle with torque meter (f)
  dyno:         {inertia: 1.5 kg m^2}      # absorbing dynamometer
elements:
  in_ujoint:    {type: spring, between: [actuator, in_spindle], stiffness: 12000 Nm/rad}    # (b)
  in_shaft:     {type: spring, between: [in_spindle, cover_pump], stiffness: 40000 Nm/rad}  # (d)
  damper:       {type: spring, between: [cover_pump, spring_mid], stiffness: 11 Nm/deg}       # free part (in series with damper_stick, damper_stick2: 4.5 Nm/deg)
  damper_loss:  {type: structural_damper, across: damper, loss_factor: 0.02, reference: 70 Hz}
  damper_stick: {type: spring, between: [spring_mid, stick_mid], stiffness: 13.75 Nm/deg}  # hidden: segment that sticks first
  stick_fric:   {type: friction, between: [spring_mid, stick_mid], slip_speed: 0.3 rad/s,   # hidden
                 torque: {table: {speed: [0 rpm, 750 rpm, 1200 rpm, 1500 rpm, 1800 rpm, 2000 rpm, 3000 rpm], torque: [0 Nm, 0 Nm, 20 Nm, 60 Nm, 80 Nm, 100 Nm, 200 Nm]}}}
  damper_stick2: {type: spring, between: [stick_mid, turbine_hub], stiffness: 17.0 Nm/deg}  # hidden: segment that sticks last
  stick_fric2:  {type: friction, between: [stick_mid, turbine_hub], slip_speed: 0.3 rad/s,   # hidden
                 torque: {table: {speed: [0 rpm, 750 rpm, 1200 rpm, 1500 rpm, 1800 rpm, 2000 rpm, 3000 rpm], torque: [0 Nm, 0 Nm, 3 Nm, 9.5 Nm, 40 Nm, 55 Nm, 135 Nm]}}}
  damper_damping: {type: damper, between: [cover_pump, turbine_hub], damping: 0.2 Nm/rpm}   # Table 3.9 damping 1
  damper_fric:  {type: friction, between: [cover_pump, turbine_hub], slip_speed: 0.3 rad/s,
                 torque: {table: {speed: [0 rpm, 750 rpm, 1200 rpm, 1500 rpm, 1800 rpm, 2000 rpm], torque: [4 Nm, 4 Nm, 10 Nm, 15 Nm, 15 Nm, 20 Nm]}}}   # Table 3.10
  out_shaft:    {type: spring, between: [turbine_hub, out_spindle], stiffness: 40000 Nm/rad} # (e)
  out_ujoint:   {type: spring, between: [out_spindle, dyno], stiffness: 9500 Nm/rad}        # (g)
  dyno_control: {type: pi_speed_controller, node: dyno, kp: 8 Nm s/rad, ki: 80 Nm/rad}
excitation: {node: actuator}
sensors:
  T_in:  {torque_of: in_shaft}
  T_out: {torque_of: out_shaft}
  S_in:  {speed_of: in_spindle}
  S_out: {speed_of: out_spindle}
