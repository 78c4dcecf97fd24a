# Locked one-stage conventional damper in the test rig, with the effect CLASSES the hardware is
# suspected to have beyond the nominal model (written for calibrate_effects.yaml; section 3.5.4's
# hypothesis for the stiffening with speed of Table 3.8: spring coils that stick):
#  - the 3 Nm/deg spring set split into a free part (damper) and two segments in series that
#    can stick to the guide under the centrifugal load, one after the other as speed rises
#    (damper_stick with stick_fric, damper_stick2 with stick_fric2, friction tables over speed).
#    Started as three equal thirds of the nominal spring (9 + 9 + 9 Nm/deg in series =
#    3 Nm/deg); the coils between the parts (spring_mid, stick_mid) get 0.0025 kg m^2 each, an
#    estimate (a share of ~0.6 kg of coils at 90 mm), held: their local modes lie far above the
#    band. The new segments get the baseline's structural loss (0.02).
#  - stick_fric started proportional to speed^2 from a guessed 10 Nm at 1000 rpm (5.6/14.4/22.5/
#    40 Nm), stick_fric2 at half of that (the outer coils, nearer the guide, are assumed to stick
#    first: this also tells the two otherwise interchangeable segments apart).
#  - the damper friction table re-knotted at the test speeds, started from the baseline table
#    (Table 3.2) interpolated there (2, 2.2, 2.5, 3 Nm).
# Every table has one knot per test speed (750/1200/1500/2000 rpm). Every other value is the
# baseline's (baseline.yaml). Nothing here is taken from the truth model.
model: one_stage_cd_locked
description: one-stage CD, clutch locked, nominal values plus two sticking spring segments and a per-test-speed friction table
nodes:
  actuator:     {inertia: 0.05 kg m^2}     # torsional actuator and input coupling (a)
  in_spindle:   {inertia: 0.012 kg m^2}    # input spindle with torque meter (c)
  cover_pump:   {inertia: 0.31 kg m^2}     # cover, piston and pump, locked together (damper input)
  spring_mid:   {inertia: 0.0025 kg m^2}   # coils between the free part and the first sticking segment (estimate)
  stick_mid:    {inertia: 0.0025 kg m^2}   # coils between the two sticking segments (estimate)
  turbine_hub:  {inertia: 0.17 kg m^2}     # turbine (downstream of the damper), output hub, turbine shaft
  out_spindle:  {inertia: 0.015 kg m^2}    # output spindle with torque meter (f)
  dyno:         {inertia: 1.5 kg m^2}      # absorbing dynamometer
elements:
  in_ujoint:    {type: spring, between: [actuator, in_spindle], stiffness: 12000 Nm/rad}    # (b)
  in_shaft:     {type: spring, between: [in_spindle, cover_pump], stiffness: 40000 Nm/rad}  # (d)
  damper:       {type: spring, between: [cover_pump, spring_mid], stiffness: 9 Nm/deg}      # free part
  damper_loss:  {type: structural_damper, across: damper, loss_factor: 0.02, reference: 70 Hz}
  damper_stick: {type: spring, between: [spring_mid, stick_mid], stiffness: 9 Nm/deg}       # segment that sticks first
  damper_stick_loss: {type: structural_damper, across: damper_stick, loss_factor: 0.02, reference: 70 Hz}
  stick_fric:   {type: friction, between: [spring_mid, stick_mid], slip_speed: 0.3 rad/s,
                 torque: {table: {speed: [750 rpm, 1200 rpm, 1500 rpm, 2000 rpm], torque: [5.6 Nm, 14.4 Nm, 22.5 Nm, 40 Nm]}}}
  damper_stick2: {type: spring, between: [stick_mid, turbine_hub], stiffness: 9 Nm/deg}     # segment that sticks last
  damper_stick2_loss: {type: structural_damper, across: damper_stick2, loss_factor: 0.02, reference: 70 Hz}
  stick_fric2:  {type: friction, between: [stick_mid, turbine_hub], slip_speed: 0.3 rad/s,
                 torque: {table: {speed: [750 rpm, 1200 rpm, 1500 rpm, 2000 rpm], torque: [2.8 Nm, 7.2 Nm, 11.25 Nm, 20 Nm]}}}
  damper_damping: {type: damper, between: [cover_pump, turbine_hub], damping: 0 Nm/rpm}     # not a design value (to be fitted)
  damper_fric:  {type: friction, between: [cover_pump, turbine_hub], slip_speed: 0.3 rad/s,
                 torque: {table: {speed: [750 rpm, 1200 rpm, 1500 rpm, 2000 rpm], torque: [2 Nm, 2.2 Nm, 2.5 Nm, 3 Nm]}}}   # Table 3.2 at the test speeds
  out_shaft:    {type: spring, between: [turbine_hub, out_spindle], stiffness: 40000 Nm/rad} # (e)
  out_ujoint:   {type: spring, between: [out_spindle, dyno], stiffness: 9500 Nm/rad}        # (g)
  dyno_control: {type: pi_speed_controller, node: dyno, kp: 8 Nm s/rad, ki: 80 Nm/rad}
excitation: {node: actuator}
sensors:
  T_in:  {torque_of: in_shaft}
  T_out: {torque_of: out_shaft}
  S_in:  {speed_of: in_spindle}
  S_out: {speed_of: out_spindle}
