// The diagnosis scenarios on linear campaigns (docs/diagnosis.md "Proof"): a truth that is a
// shipped baseline with exactly one effect hidden (an edit of its text with yaml_patch), the
// campaign measured on the truth's linear (describing-function) TTFRF with 0.1 % multiplicative
// noise (seed 1; 0.009 dB rms), the shipped CALIB (its band widened where the effect acts above
// it) and the effect diagnosis should find. Written once for tests/scenarios/diagnosis and the
// regression suite (benchmarks/regression.cpp), which runs each as a case.
//
// Where an effect adds parameters of its own (rig_dof's new node and spring), the truth names them
// as the effect does, so every fitted value has its truth at the same path.
#pragma once

#include "common/yaml_patch.hpp"
#include "estimation/data/dataset.hpp"
#include "models/model_loader.hpp"
#include "tests/estimation/calibration/synthetic_helpers.hpp"

#include <fstream>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace ttfit::testing::scenarios {

struct LinearScenario {
  std::string id;              // "added_inertia hub": the case's name in the regression suite
  std::string campaign;        // configs/campaigns/<campaign>/: its baseline.yaml and calibrate.yaml
  std::string base_text;       // the baseline model's text (the model diagnosed)
  std::string truth_text;      // the baseline with the effect
  std::string calib_text;      // the CALIB the stage is fitted with
  std::vector<double> speeds_rpm;
  double f0_Hz = 0, f1_Hz = 0, df_Hz = 0, amplitude_Nm = 0;
  double mean_torque_Nm = 0;   // at every point
  std::string effect, target;  // the hidden effect ("" for the control: nothing hidden)

  std::string Dir() const { return std::string(TTFIT_SOURCE_DIR) + "/configs/campaigns/" + campaign + "/"; }
};

inline std::string ReadText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path + ": cannot read");
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// The campaign measured on `truth` at `speeds`, tones f0..f1 by df, `amplitude_Nm` per tone and
// `mean_torque_Nm`, with 0.1 % noise on the magnitude (seed 1).
inline data::Dataset LinearCampaign(const models::Model& truth, const std::vector<double>& speeds, double f0, double f1,
                                    double df, double amplitude_Nm, double mean_torque_Nm = 0) {
  data::Dataset ds = calibration::testing::PerfectDataset(truth, speeds, calibration::testing::Tones(f0, f1, df), amplitude_Nm);
  if (mean_torque_Nm != 0) {
    for (auto& p : ds.points) p.mean_torque_Nm = mean_torque_Nm;
    ds = calibration::testing::WithModelTtfrf(std::move(ds), truth);
  }
  std::mt19937_64 rng(1);
  std::normal_distribution<double> noise(0, 0.001);
  for (auto& p : ds.points) {
    for (double& m : p.ttfrf) m *= 1 + noise(rng);
  }
  return ds;
}

inline data::Dataset Campaign(const LinearScenario& s) {
  return LinearCampaign(models::LoadModelFromString(s.truth_text, "truth"), s.speeds_rpm, s.f0_Hz, s.f1_Hz, s.df_Hz,
                        s.amplitude_Nm, s.mean_torque_Nm);
}

// The one-stage TD baseline with `truth_text`, the shipped CALIB with `bands` (empty: as shipped).
inline LinearScenario OneStage(std::string id, std::string truth_text, const std::string& bands, double f0, double f1, double df,
                               std::string effect, std::string target) {
  LinearScenario s;
  s.id = std::move(id);
  s.campaign = "one_stage_td_locked";
  s.base_text = ReadText(s.Dir() + "baseline.yaml");
  s.truth_text = truth_text.empty() ? s.base_text : std::move(truth_text);
  s.calib_text = ReadText(s.Dir() + "calibrate.yaml");
  if (!bands.empty()) s.calib_text = yaml_patch::ReplaceValue(s.calib_text, "calibrate.yaml", {"bands"}, bands);
  s.speeds_rpm = {750, 1250, 1500, 2000};
  s.f0_Hz = f0, s.f1_Hz = f1, s.df_Hz = df, s.amplitude_Nm = 10;
  s.effect = std::move(effect);
  s.target = std::move(target);
  return s;
}

// Scenario 7, the control: measured on the baseline itself.
inline LinearScenario NothingHidden() { return OneStage("control", "", "", 3, 16, 0.25, "", ""); }

// Scenario 4: the hub carries 0.008 kg m^2 more than the model counts (0.020 against 0.012); the
// band widened to 40 Hz, where the hub takes part in the rig's upper modes.
inline LinearScenario AddedInertiaOnTheHub() {
  const std::string base = ReadText(std::string(TTFIT_SOURCE_DIR) + "/configs/campaigns/one_stage_td_locked/baseline.yaml");
  return OneStage("added_inertia hub", yaml_patch::ReplaceValue(base, "truth", {"nodes", "hub", "inertia"}, "0.02 kg m^2"), "[3, 40]",
                  3, 40, 0.5, "added_inertia", "hub");
}

// Scenario 6: the dyno's PI speed controller (kp 8 Nm s/rad, ki 80 Nm/rad), which the baseline
// lacks; the band starts at 0.5 Hz, below the controller's ~1 Hz mode. The truth's controller is
// the baseline's dyno_control, named as the effect names its own (speed_control).
inline LinearScenario TheDynoSpeedController() {
  LinearScenario s = OneStage("speed_controller dyno", "", "[0.5, 16]", 0.5, 16, 0.25, "speed_controller", "dyno");
  s.base_text = yaml_patch::RemoveMapEntry(s.truth_text, "baseline.yaml", {"elements"}, "dyno_control");
  s.truth_text = yaml_patch::InsertMapEntry(s.base_text, "truth", {"elements"}, "speed_control",
                                            "{type: pi_speed_controller, node: dyno, kp: 8 Nm s/rad, ki: 80 Nm/rad}");
  return s;
}

// Scenario 3: the damper's stiffness rises 15 -> 19 Nm/deg over the test speeds (the one-stage
// CD failure of Table 3.8); the model has a constant one.
inline LinearScenario StiffnessThatRisesWithSpeed() {
  const std::string base = ReadText(std::string(TTFIT_SOURCE_DIR) + "/configs/campaigns/one_stage_td_locked/baseline.yaml");
  return OneStage("speed_stiffness damper",
                  yaml_patch::ReplaceValue(base, "truth", {"elements", "damper", "stiffness"},
                                           "{table: {speed: [750 rpm, 1250 rpm, 1500 rpm, 2000 rpm], stiffness: [15 Nm/deg, "
                                           "16 Nm/deg, 17 Nm/deg, 19 Nm/deg]}}"),
                  "", 3, 16, 0.25, "speed_stiffness", "damper");
}

// Scenario 3 under the two-parameter law: the damper is 14 Nm/deg at rest and stiffens by 30 % of
// that at 2000 rpm (k (1 + 0.3 (speed / 2000 rpm)^2): 14.6 / 15.6 / 16.4 / 18.2 Nm/deg at the
// test speeds); the model has a constant stiffness.
inline LinearScenario StiffeningLawOnTheDamper() {
  const std::string base = ReadText(std::string(TTFIT_SOURCE_DIR) + "/configs/campaigns/one_stage_td_locked/baseline.yaml");
  std::string t = yaml_patch::ReplaceValue(base, "truth", {"elements", "damper", "stiffness"}, "14 Nm/deg");
  t = yaml_patch::InsertMapEntry(t, "truth", {"elements", "damper"}, "stiffening", "{a: 0.3, ref_speed: 2000 rpm}");
  return OneStage("stiffening_law damper", t, "", 3, 16, 0.25, "stiffening_law", "damper");
}

// Catalog effect 9: the output u-joint is a coupling of 0.3 kg m^2 between two 19000 Nm/rad parts
// (in series the 9500 Nm/rad the model has), damped by 5 Nm s/rad: a rig mode near 50 Hz; the
// band reaches 60 Hz. Named as rig_dof names its parts (out_ujoint_mid, out_ujoint_rig).
inline LinearScenario AnExtraRigDof() {
  const std::string base = ReadText(std::string(TTFIT_SOURCE_DIR) + "/configs/campaigns/one_stage_td_locked/baseline.yaml");
  std::string t = yaml_patch::ReplaceValue(base, "truth", {"elements", "out_ujoint", "between"}, "[out_spindle, out_ujoint_mid]");
  t = yaml_patch::ReplaceValue(t, "truth", {"elements", "out_ujoint", "stiffness"}, "19000 Nm/rad");
  t = yaml_patch::InsertMapEntry(t, "truth", {"nodes"}, "out_ujoint_mid", "{inertia: 0.3 kg m^2}");
  t = yaml_patch::InsertMapEntry(t, "truth", {"elements"}, "out_ujoint_rig",
                                 "{type: spring_damper, between: [out_ujoint_mid, dyno], stiffness: 19000 Nm/rad, damping: 5 Nm s/rad}");
  return OneStage("rig_dof out_ujoint", t, "[3, 60]", 3, 60, 0.5, "rig_dof", "out_ujoint");
}

// Catalog effect 8: 0.3 deg of play in the output u-joint's spline; the campaign runs at 20 Nm mean
// torque and 10 Nm per tone, so near the damper mode the transmitted dynamic torque exceeds the
// mean and the play opens over part of each cycle; 3-40 Hz.
inline LinearScenario LashInTheOutputShaft() {
  const std::string base = ReadText(std::string(TTFIT_SOURCE_DIR) + "/configs/campaigns/one_stage_td_locked/baseline.yaml");
  std::string t = yaml_patch::ReplaceValue(base, "truth", {"elements", "out_ujoint", "type"}, "lash");
  t = yaml_patch::InsertMapEntry(t, "truth", {"elements", "out_ujoint"}, "damping", "0 Nm s/rad");
  t = yaml_patch::InsertMapEntry(t, "truth", {"elements", "out_ujoint"}, "backlash", "0.3 deg");
  LinearScenario s = OneStage("lash out_ujoint", t, "[3, 40]", 3, 40, 0.5, "lash", "out_ujoint");
  s.mean_torque_Nm = 20;
  return s;
}

// Scenario 5 (Tables 5.2-5.4): the damper_cpa absorber's damping is 0.001 / 0.004 / 0.0025 /
// 0.003 Nm s/rad at the four test speeds; the CALIB fits one constant.
inline LinearScenario CpaDampingTableOverSpeed() {
  LinearScenario s;
  s.id = "cpa_damping cpa";
  s.campaign = "damper_cpa_locked";
  s.base_text = ReadText(s.Dir() + "baseline.yaml");
  s.truth_text = yaml_patch::ReplaceValue(s.base_text, "truth", {"elements", "cpa", "damping"},
                                          "{table: {speed: [1200 rpm, 1500 rpm, 1800 rpm, 2000 rpm], damping: [0.001 Nm s/rad, "
                                          "0.004 Nm s/rad, 0.0025 Nm s/rad, 0.003 Nm s/rad]}}");
  s.calib_text = ReadText(s.Dir() + "calibrate.yaml");
  s.speeds_rpm = {1200, 1500, 1800, 2000};
  s.f0_Hz = 3, s.f1_Hz = 80, s.df_Hz = 0.5, s.amplitude_Nm = 30;
  s.effect = "cpa_damping";
  s.target = "cpa";
  return s;
}

// Scenarios 2 and 8 (ATF damping, and two effects at once) run on the shipped time-domain
// campaign of one_stage_td_locked with this CALIB: the shipped one with the loss factor held at
// its nominal 0.22 (its parameters[1]), so nothing soaks up the ATF damping.
inline std::string OneStageCalibWithTheLossHeld() {
  return yaml_patch::RemoveSequenceItem(ReadText(std::string(TTFIT_SOURCE_DIR) + "/configs/campaigns/one_stage_td_locked/calibrate.yaml"),
                                        "calibrate.yaml", {"parameters"}, 1);
}

// Chapter 4's K-curve scenario runs on the shipped open_tc_d campaign with this CALIB: the shipped
// one with the K knots held at the catalogue curve (only the fluid lag free).
inline std::string OpenTcDCalibWithTheKCurveHeld() {
  std::string calib = ReadText(std::string(TTFIT_SOURCE_DIR) + "/configs/campaigns/open_tc_d/calibrate.yaml");
  const auto from = calib.find("parameters:"), to = calib.find("objective:");
  if (from == std::string::npos || to == std::string::npos) throw std::runtime_error("open_tc_d/calibrate.yaml: no parameters: ... objective:");
  calib.replace(from, to - from, "parameters:\n  - {path: converter.lag, initial: 5 ms, lower: 1 ms, upper: 20 ms}\n");
  return calib;
}

// The candidates the open-converter scenarios B and C fit (inertia, damping and speed stiffness;
// the friction candidates left out for time: they rank far below on the full catalog).
inline const std::vector<std::string>& OpenConverterCandidates() {
  static const std::vector<std::string> e = {"flow_inertia", "added_inertia", "viscous_damping", "speed_stiffness"};
  return e;
}

// Every linear scenario, in the order the suite runs them.
inline std::vector<LinearScenario> LinearScenarios() {
  return {NothingHidden(),         AddedInertiaOnTheHub(),     TheDynoSpeedController(), StiffnessThatRisesWithSpeed(),
          StiffeningLawOnTheDamper(), AnExtraRigDof(),         LashInTheOutputShaft(),   CpaDampingTableOverSpeed()};
}

}  // namespace ttfit::testing::scenarios
