# Open torque converter in the rig: hardware A of the dissertation's chapter 4 (one-stage
# turbine damper, the highest K factor), clutch open. The K and TR curves are our own (the
# dissertation withholds them), chosen so that the linear TTFRF T_out/T_in lands on the test
# findings of open_tc_findings (tests/reference/open_tc_findings.csv): the low pass of the
# converter has its -3 dB cutoff (against the gain at 0.05 Hz) at 1.62 Hz at SR 0.2 and 4.91 Hz
# at SR 0.9 (1.65 Hz at SR 0.6, 2.39 Hz at SR 0.8, 8.2 Hz at SR 0.93), and the turbine-damper
# mode sits at 26.1 Hz, near the model's 27 Hz (the test showed 25 Hz, which the dissertation
# matched with 0.015 kg m^2 more turbine inertia below SR 0.9).
# The operating point is the output speed the dyno holds and the 75 Nm mean input torque
# (Table 4.1); the steady state finds the pump speed, so SR follows:
#   output  289 rpm -> SR 0.20     911 rpm -> SR 0.60    1700 rpm -> SR 0.90    2241 rpm -> SR 0.95
#           589 rpm -> SR 0.40    1319 rpm -> SR 0.80    1933 rpm -> SR 0.93
model: open_tc_a
description: open torque converter A (one-stage TD) in the rig, capacity-factor model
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
