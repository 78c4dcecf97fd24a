# ttfit synth truth sidecar: NOT read by any fitting command
format: ttfit-truth
version: 1
dataset: cpa_pinned_straight_spring.h5
model: cpa_build_c_truth
truth_file: configs/campaigns/cpa_pinned_straight_spring/truth.yaml
plan_file: configs/campaigns/cpa_pinned_straight_spring/plan.yaml
synth:
  seed: 1
  snr_dB: 40
  noise: white Gaussian on T_in, T_out, S_in, S_out; sigma = dynamic RMS / 10^(snr_dB/20) per channel and record
  imbalance_Nm: 0.5
  imbalance: first order (output speed / 60 Hz) on T_out, random phase per record
hidden_effects:
  - tuning order 1.95 (design 2), CPA damping vs speed (Table 5.4), as build A
  - arc_spring.stiffness 48 Nm/deg (nominal 43), as build A
parameters:
  - {path: actuator.inertia, si: 0.05, si_unit: kg m^2, value: 0.05, unit: kg m^2}
  - {path: in_spindle.inertia, si: 0.012, si_unit: kg m^2, value: 0.012, unit: kg m^2}
  - {path: pump.inertia, si: 0.22, si_unit: kg m^2, value: 0.22, unit: kg m^2}
  - {path: turbine.inertia, si: 0.09, si_unit: kg m^2, value: 0.09, unit: kg m^2}
  - {path: hub.inertia, si: 0.012, si_unit: kg m^2, value: 0.012, unit: kg m^2}
  - {path: out_spindle.inertia, si: 0.015, si_unit: kg m^2, value: 0.015, unit: kg m^2}
  - {path: dyno.inertia, si: 1.5, si_unit: kg m^2, value: 1.5, unit: kg m^2}
  - {path: in_ujoint.stiffness, si: 12000, si_unit: Nm/rad, value: 12000, unit: Nm/rad}
  - {path: in_shaft.stiffness, si: 40000, si_unit: Nm/rad, value: 40000, unit: Nm/rad}
  - {path: arc_spring.stiffness, si: 2750.1974166279515, si_unit: Nm/rad, value: 48, unit: Nm/deg}
  - {path: cpa.mass, si: 0.3, si_unit: kg, value: 0.3, unit: kg}
  - {path: cpa.pivot_radius, si: 0.08, si_unit: m, value: 80, unit: mm}
  - {path: cpa.order, si: 1.95, si_unit: ""}
  - {path: "cpa.damping[0]", si: 0.001, si_unit: Nm s/rad, value: 0.001, unit: Nm s/rad}
  - {path: "cpa.damping[1]", si: 0.003, si_unit: Nm s/rad, value: 0.003, unit: Nm s/rad}
  - {path: "cpa.damping[2]", si: 0.002, si_unit: Nm s/rad, value: 0.002, unit: Nm s/rad}
  - {path: "cpa.damping[3]", si: 0.003, si_unit: Nm s/rad, value: 0.003, unit: Nm s/rad}
  - {path: straight_damping.damping, si: 0, si_unit: Nm s/rad, value: 0, unit: Nm/rpm}
  - {path: straight_fric.torque, si: 5, si_unit: Nm, value: 5, unit: Nm}
  - {path: straight_fric.slip_speed, si: 0.3, si_unit: rad/s, value: 0.3, unit: rad/s}
  - {path: out_shaft.stiffness, si: 40000, si_unit: Nm/rad, value: 40000, unit: Nm/rad}
  - {path: out_ujoint.stiffness, si: 9500, si_unit: Nm/rad, value: 9500, unit: Nm/rad}
  - {path: dyno_control.kp, si: 8, si_unit: Nm s/rad, value: 8, unit: Nm s/rad}
  - {path: dyno_control.ki, si: 80, si_unit: Nm/rad, value: 80, unit: Nm/rad}
  - {path: arc_loss.loss_factor, si: 0.02, si_unit: ""}
  - {path: arc_loss.reference, si: 439.822971502571, si_unit: rad/s, value: 70, unit: Hz}
truth_text: |
  # Variant configs/campaigns/cpa_pinned_straight_spring/truth.yaml written out in full (base configs/campaigns/cpa_unmodified/truth.yaml)
  # Truth model of the synthetic cpa_unmodified campaign (input to `ttfit synth`): chapter 5's
  # build A, the damper with CPA as built (nothing pinned), in the rig of damper_cpa_locked, with
  # the same CPA as the cpa_pinned_damper campaign's truth (build D: one converter, four builds).
  # Hidden from the nominal model (configs/campaigns/cpa_study_joint/model_unmodified.yaml):
  #  1. the CPA's measured tuning order 1.95 (design 2) and its damping table of speed
  #     (Table 5.4's final column at 600/1200/1800/2100 rpm: 0.001/0.003/0.002/0.003 Nm s/rad),
  #     shared with builds D (cpa_pinned_damper) and, pinned, B (cpa_pinned_cpa);
  #  2. the arc spring's stiffness, 48 Nm/deg (nominal 43), shared with build B;
  #  3. this build's straight spring, 58 Nm/deg (nominal 55; build B has its own).
  # No fitting command reads this file.
  # hidden_effects:
  #   - tuning order 1.95 (design 2), CPA damping vs speed (Table 5.4)
  #   - arc_spring.stiffness 48 Nm/deg (nominal 43)
  #   - straight_spring.stiffness 58 Nm/deg (nominal 55)
  model: "cpa_build_c_truth"
  description: "CPA study build C (straight spring pinned), truth of the synthetic campaign"
  nodes:
    actuator:     {inertia: 0.05 kg m^2}     # torsional actuator and input coupling (a)
    in_spindle:   {inertia: 0.012 kg m^2}    # input spindle with torque meter (c)
    pump:         {inertia: 0.22 kg m^2}     # cover, piston, pump, locked together
    turbine:      {inertia: 0.09 kg m^2}     # turbine with intermediate plate (CPA host)
    hub:          {inertia: 0.012 kg m^2}    # damper output hub and turbine shaft
    out_spindle:  {inertia: 0.015 kg m^2}    # output spindle with torque meter (f)
    dyno:         {inertia: 1.5 kg m^2}      # absorbing dynamometer
  elements:
    in_ujoint:    {type: spring, between: [actuator, in_spindle], stiffness: 12000 Nm/rad}    # (b)
    in_shaft:     {type: spring, between: [in_spindle, pump], stiffness: 40000 Nm/rad}        # (d)
    arc_spring:   {type: spring, between: [pump, turbine], stiffness: 48 Nm/deg}   # hidden: 43 nominal
    arc_loss:     {type: structural_damper, across: arc_spring, loss_factor: 0.02, reference: 70 Hz}
    cpa:          {type: cpa, host: turbine, mass: 0.3 kg, count: 4, pivot_radius: 80 mm, order: 1.95,
                   damping: {table: {speed: [600 rpm, 1200 rpm, 1800 rpm, 2100 rpm],
                                     damping: [0.001 Nm s/rad, 0.003 Nm s/rad, 0.002 Nm s/rad, 0.003 Nm s/rad]}}}
    straight_spring: {type: spring, between: [turbine, hub], stiffness: 58 Nm/deg}   # hidden: 55 nominal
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
  pinned: ["straight_spring"]

