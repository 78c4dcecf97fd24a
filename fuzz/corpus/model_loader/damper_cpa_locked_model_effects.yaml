# Locked damper with CPA in the test rig, with the effect CLASSES the hardware is suspected to
# have beyond the nominal model (written for calibrate_effects.yaml; the classes of section
# 3.5.3 and chapter 5):
#  - arc-spring stiffening with speed: the 43 Nm/deg arc spring split into a free part
#    (arc_spring) and a part whose coils stick to the guide under the centrifugal load
#    (arc_stick, with arc_stick_fric in parallel, a friction table over speed). Started as two
#    equal halves of the nominal arc (86 + 86 Nm/deg in series = 43 Nm/deg); the coils between
#    them (arc_mid) get 0.003 kg m^2, an estimate (about half of two 0.4 kg arcs at 85 mm), held;
#    its local mode (> 250 Hz) is far out of band. arc_stick_loss is the baseline's structural
#    loss (0.02) on the new segment.
#  - arc guide friction (arc_guide_fric, pump -> turbine): hysteresis of the whole arc, a table
#    over speed, started at 10 Nm at every speed (a guess of the straight spring's order x 2).
#  - CPA viscous damping varying with speed (Tables 5.2-5.4 show it does): a damping table
#    started at the baseline's constant 0.002 Nm s/rad.
#  - arc_stick_fric started at 100 Nm at every speed: the segment is assumed stuck at the test
#    speeds (the measured fn, 12.2-12.5 Hz, lies above the nominal model's 11.9 Hz), which
#    needs a friction of the order of the arc's dynamic torque near resonance (peak TTFRF ~3
#    x 30 Nm). (A start proportional to speed^2 from 30 Nm at 1200 rpm ends, with the modal
#    weights of calibrate_effects.yaml, in a worse minimum where the segment slips at 1500 rpm:
#    cost 61-78 vs 15, fn -4 % there.)
# Every table has one knot per test speed (1200/1500/1800/2000 rpm). Every other value is the
# baseline's (baseline.yaml). Nothing here is taken from the truth model.
model: damper_cpa_locked
description: damper with CPA, clutch locked, nominal values plus sticking arc-spring segment, arc guide friction and CPA damping table
nodes:
  actuator:     {inertia: 0.05 kg m^2}     # torsional actuator and input coupling (a)
  in_spindle:   {inertia: 0.012 kg m^2}    # input spindle with torque meter (c)
  pump:         {inertia: 0.22 kg m^2}     # cover, piston, pump, locked together
  arc_mid:      {inertia: 0.003 kg m^2}    # arc-spring coils between the free and the sticking part (estimate)
  turbine:      {inertia: 0.09 kg m^2}     # turbine with intermediate plate (CPA host)
  hub:          {inertia: 0.012 kg m^2}    # damper output hub and turbine shaft
  out_spindle:  {inertia: 0.015 kg m^2}    # output spindle with torque meter (f)
  dyno:         {inertia: 1.5 kg m^2}      # absorbing dynamometer
elements:
  in_ujoint:    {type: spring, between: [actuator, in_spindle], stiffness: 12000 Nm/rad}    # (b)
  in_shaft:     {type: spring, between: [in_spindle, pump], stiffness: 40000 Nm/rad}        # (d)
  arc_spring:   {type: spring, between: [pump, arc_mid], stiffness: 86 Nm/deg}              # free part of the arc
  arc_loss:     {type: structural_damper, across: arc_spring, loss_factor: 0.02, reference: 70 Hz}
  arc_stick:    {type: spring, between: [arc_mid, turbine], stiffness: 86 Nm/deg}           # part that can stick
  arc_stick_loss: {type: structural_damper, across: arc_stick, loss_factor: 0.02, reference: 70 Hz}
  arc_stick_fric: {type: friction, between: [arc_mid, turbine], slip_speed: 0.3 rad/s,
                 torque: {table: {speed: [1200 rpm, 1500 rpm, 1800 rpm, 2000 rpm], torque: [100 Nm, 100 Nm, 100 Nm, 100 Nm]}}}
  arc_guide_fric: {type: friction, between: [pump, turbine], slip_speed: 0.3 rad/s,
                 torque: {table: {speed: [1200 rpm, 1500 rpm, 1800 rpm, 2000 rpm], torque: [10 Nm, 10 Nm, 10 Nm, 10 Nm]}}}
  cpa:          {type: cpa, host: turbine, mass: 0.3 kg, count: 4, pivot_radius: 80 mm, order: 2,
                 damping: {table: {speed: [1200 rpm, 1500 rpm, 1800 rpm, 2000 rpm], damping: [0.002 Nm s/rad, 0.002 Nm s/rad, 0.002 Nm s/rad, 0.002 Nm s/rad]}}}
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
