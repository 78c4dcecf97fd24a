# ttfit synth truth sidecar: NOT read by any fitting command
format: ttfit-truth
version: 1
dataset: tritone_td_locked.h5
model: tritone_td_locked
truth_file: configs/campaigns/tritone_td_locked/truth.yaml
plan_file: configs/campaigns/tritone_td_locked/plan.yaml
synth:
  seed: 1
  snr_dB: 40
  noise: white Gaussian on T_in, T_out, S_in, S_out; sigma = dynamic RMS / 10^(snr_dB/20) per channel and record
  imbalance_Nm: 0.5
  imbalance: first order (output speed / 60 Hz) on T_out, random phase per record
hidden_effects:
  - speed-dependent friction (damper_fric.torque 1/2.5/4/6 Nm at 750/1250/1500/2000 rpm)
  - ATF damping 0.05 Nm/rpm across the damper (atf_damping)
  - stiffness 17 Nm/deg instead of the nominal 15 Nm/deg
parameters:
  - {path: actuator.inertia, si: 0.05, si_unit: kg m^2, value: 0.05, unit: kg m^2}
  - {path: in_spindle.inertia, si: 0.012, si_unit: kg m^2, value: 0.012, unit: kg m^2}
  - {path: pump_turbine.inertia, si: 0.26, si_unit: kg m^2, value: 0.26, unit: kg m^2}
  - {path: hub.inertia, si: 0.012, si_unit: kg m^2, value: 0.012, unit: kg m^2}
  - {path: out_spindle.inertia, si: 0.015, si_unit: kg m^2, value: 0.015, unit: kg m^2}
  - {path: dyno.inertia, si: 1.5, si_unit: kg m^2, value: 1.5, unit: kg m^2}
  - {path: in_ujoint.stiffness, si: 12000, si_unit: Nm/rad, value: 12000, unit: Nm/rad}
  - {path: in_shaft.stiffness, si: 40000, si_unit: Nm/rad, value: 40000, unit: Nm/rad}
  - {path: damper.stiffness, si: 974.0282517223995, si_unit: Nm/rad, value: 17, unit: Nm/deg}
  - {path: atf_damping.damping, si: 0.47746482927568606, si_unit: Nm s/rad, value: 0.05, unit: Nm/rpm}
  - {path: "damper_fric.torque[0]", si: 1, si_unit: Nm, value: 1, unit: Nm}
  - {path: "damper_fric.torque[1]", si: 2.5, si_unit: Nm, value: 2.5, unit: Nm}
  - {path: "damper_fric.torque[2]", si: 4, si_unit: Nm, value: 4, unit: Nm}
  - {path: "damper_fric.torque[3]", si: 6, si_unit: Nm, value: 6, unit: Nm}
  - {path: damper_fric.slip_speed, si: 0.3, si_unit: rad/s, value: 0.3, unit: rad/s}
  - {path: out_shaft.stiffness, si: 40000, si_unit: Nm/rad, value: 40000, unit: Nm/rad}
  - {path: out_ujoint.stiffness, si: 9500, si_unit: Nm/rad, value: 9500, unit: Nm/rad}
  - {path: dyno_control.kp, si: 8, si_unit: Nm s/rad, value: 8, unit: Nm s/rad}
  - {path: dyno_control.ki, si: 80, si_unit: Nm/rad, value: 80, unit: Nm/rad}
  - {path: damper_loss.loss_factor, si: 0.22, si_unit: ""}
  - {path: damper_loss.reference, si: 439.822971502571, si_unit: rad/s, value: 70, unit: Hz}
truth_text: |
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

