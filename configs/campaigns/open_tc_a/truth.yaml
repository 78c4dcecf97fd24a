# Truth model of the synthetic open_tc_a campaign (input to `ttfit synth`). Hidden from the
# baseline: the reflected inertia of the toroidal ATF flow on the turbine, 0.015 kg m^2 at
# SR -> 0 falling linearly to nothing at SR 0.95 (the dissertation's 0.015 kg m^2 below SR 0.9,
# chapter 4), which puts the turbine-damper mode 1.5 Hz lower at SR 0.2 and leaves it at SR 0.93.
# No fitting command reads this file.
# hidden_effects:
#   - flow inertia on the turbine (flow_inertia: 0.015 kg m^2 at SR 0, vanishing at SR 0.95)
model: open_tc_a
description: open converter A (one-stage TD) in the rig, truth with the flow inertia on the turbine
nodes:
  actuator:    {inertia: 0.05 kg m^2}
  in_spindle:  {inertia: 0.012 kg m^2}
  pump:        {inertia: 0.085 kg m^2}    # cover, pump shell and impeller, the ATF they carry
  turbine:     {inertia: 0.09 kg m^2}    # turbine and the damper's input side
  hub:         {inertia: 0.012 kg m^2}
  out_spindle: {inertia: 0.015 kg m^2}
  dyno:        {inertia: 1.5 kg m^2}
elements:
  in_ujoint:    {type: spring, between: [actuator, in_spindle], stiffness: 12000 Nm/rad}
  in_shaft:     {type: spring, between: [in_spindle, pump], stiffness: 40000 Nm/rad}
  converter:    {type: torque_converter, pump: pump, turbine: turbine, lag: 5 ms,
                 capacity_factor: {table: {speed_ratio: [0, 0.4, 0.7, 0.85, 0.93, 0.98],
                                           capacity_factor: {values: [165, 170, 180, 200, 240, 420], unit: rpm/sqrt(Nm)}}},
                 torque_ratio: {table: {speed_ratio: [0, 0.5, 0.87, 0.95], torque_ratio: [2.0, 1.5, 1.0, 0.95]}}}
  flow:         {type: flow_inertia, node: turbine, converter: converter, inertia: 0.015 kg m^2, vanishing_speed_ratio: 0.95}
  damper:       {type: spring, between: [turbine, hub], stiffness: 56 Nm/deg}
  damper_loss:  {type: structural_damper, across: damper, loss_factor: 0.1, reference: 70 Hz}
  out_shaft:    {type: spring, between: [hub, out_spindle], stiffness: 40000 Nm/rad}
  out_ujoint:   {type: spring, between: [out_spindle, dyno], stiffness: 9500 Nm/rad}
  dyno_control: {type: pi_speed_controller, node: dyno, kp: 8 Nm s/rad, ki: 80 Nm/rad}
excitation: {node: actuator}
sensors:
  T_in:  {torque_of: in_shaft}
  T_out: {torque_of: out_shaft}
  S_in:  {speed_of: in_spindle}
  S_out: {speed_of: out_spindle}
operating: {speed_node: dyno}
