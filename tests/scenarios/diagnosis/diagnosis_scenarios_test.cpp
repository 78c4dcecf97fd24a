// Diagnosis proven on data with hidden effects (docs/diagnosis.md, "Proof"). For each case: a
// truth, a campaign, a baseline without the effect. Checked: (1) the baseline fails visibly where
// the effect acts, (2) diagnosis ranks the true effect on the true target first, (3) after
// apply and refit the rms error falls at least 5x and the fn / zeta errors meet 1 % / 5 %,
// (4) the fitted effect lies within 15 % of the truth. The truth values are read from the truth
// models (the test may; fitting code never does).
//
// Two kinds of campaign: the shipped one_stage_td_locked dataset (time-domain virtual test of
// configs/campaigns/one_stage_td_locked/truth.yaml with noise: speed-dependent friction and ATF
// damping hidden), and measurements made in the test from a truth model's linear
// (describing-function) TTFRF with 0.1 % multiplicative noise (seeded; 0.009 dB rms), where the truth is an
// edit of the shipped baseline (yaml_patch) so that exactly one effect is hidden.
#include "common/yaml_patch.hpp"
#include "estimation/data/dataset.hpp"
#include "estimation/diagnosis/diagnose.hpp"
#include "models/model_loader.hpp"
#include "models/units.hpp"
#include "tests/estimation/calibration/synthetic_helpers.hpp"
#include "tests/scenarios/diagnosis/linear_scenarios.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <random>
#include <sstream>
#include <string>

namespace ttfit::diagnosis {
namespace {

namespace ct = calibration::testing;

const std::string kTd = std::string(TTFIT_SOURCE_DIR) + "/configs/campaigns/one_stage_td_locked/";
constexpr double kNmPerRpm = 60.0 / (2 * models::kPi);  // 1 Nm/rpm in Nm s/rad

std::string Read(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  EXPECT_TRUE(in) << path;
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

DiagnoseOptions Options() {
  DiagnoseOptions o;
  o.jobs = 2;
  return o;
}

// The shipped dataset, once for the suite.
const data::Dataset& ShippedTd() {
  static const data::Dataset ds = data::ReadDataset(std::string(TTFIT_SOURCE_DIR) + "/datasets/one_stage_td_locked.h5");
  return ds;
}

using testing::scenarios::LinearCampaign;
using testing::scenarios::LinearScenario;

const Scored* Find(const Round& r, const std::string& effect, const std::string& target) {
  for (const auto& c : r.candidates) {
    if (c.candidate.effect == effect && c.candidate.target == target) return &c;
  }
  return nullptr;
}

void ExpectModalTargets(const Stage& s, double fn_pct, double zeta_pct) {
  for (const auto& m : s.figures.modal) {
    ASSERT_TRUE(m.fn_error_pct && m.zeta_error_pct) << m.id;
    EXPECT_LE(std::abs(*m.fn_error_pct), fn_pct) << m.id;
    EXPECT_LE(std::abs(*m.zeta_error_pct), zeta_pct) << m.id;
  }
}

// The fitted friction knots against the truth's law at the test speeds (a zero truth knot: below
// 0.15 Nm, 15 % of the 1 Nm the friction has at 1500 rpm).
void ExpectTruthFriction(const std::vector<EffectValue>& values) {
  const models::Model truth = models::LoadModel(kTd + "truth.yaml");
  const auto& ps = truth.parameters;
  std::vector<std::pair<double, double>> law;  // rpm, Nm
  for (int i : ps.TableKnots("damper_fric.torque")) law.push_back({*ps.info(i).table_x / models::kRpmToRadPerS, ps[i]});
  ASSERT_EQ(values.size(), 4u);
  for (const auto& v : values) {
    ASSERT_TRUE(v.knot_rpm);
    double expected = law.back().second;
    for (size_t k = 1; k < law.size(); ++k) {
      if (*v.knot_rpm <= law[k].first) {
        const double t = (*v.knot_rpm - law[k - 1].first) / (law[k].first - law[k - 1].first);
        expected = law[k - 1].second + t * (law[k].second - law[k - 1].second);
        break;
      }
    }
    if (expected == 0) {
      EXPECT_LT(v.value_si, 0.15) << v.path;
    } else {
      EXPECT_NEAR(v.value_si, expected, 0.15 * expected) << v.path;
    }
  }
}

// Scenario 1 (speed-dependent friction, one-stage TD) on the shipped campaign and CALIB, whose
// free loss factor lumps ATF shear: round 1 finds the friction law; round 2 finds nothing it may
// add, and says the loss factor absorbed the ATF damping, whose value it gives; applied as its
// held variant (--hold-absorbed), the damping takes that value with the loss factor at nominal.
TEST(DiagnosisScenario, SpeedFrictionOnTheShippedCampaignAndTheAbsorbedAtfDamping) {
  const auto& ds = ShippedTd();
  const Stage s0 = LoadStage(kTd + "calibrate.yaml", ds, Options());
  ASSERT_EQ(s0.figures.modal.size(), 4u);
  EXPECT_LT(*s0.figures.modal[3].zeta_error_pct, -8);  // (1) 2000 rpm: -10.9 %
  const Round r1 = DiagnoseStage(s0, ds, Options());
  ASSERT_EQ(r1.winner, 0) << r1.verdict;
  const Scored& win = r1.candidates[0];
  EXPECT_EQ(win.candidate.effect, "speed_friction");  // (2)
  EXPECT_EQ(win.candidate.target, "damper_fric");
  EXPECT_LT(win.delta_bic, -100);
  ExpectTruthFriction(win.values);  // (4)
  const Stage s1 = ApplyCandidate(s0, win, ds, "/tmp/ttfit-diagnosis-test", 1, Options());
  EXPECT_GE(s0.figures.rms_db / s1.figures.rms_db, 5) << s0.figures.rms_db << " -> " << s1.figures.rms_db;  // (3)
  ExpectModalTargets(s1, 1, 5);
  const Round r2 = DiagnoseStage(s1, ds, Options());
  EXPECT_EQ(r2.winner, -1) << r2.verdict;
  EXPECT_EQ(r2.verdict.rfind("no missing effect found", 0), 0u);
  const Scored* atf = Find(r2, "viscous_damping", "pump_turbine-hub");
  ASSERT_NE(atf, nullptr);
  EXPECT_EQ(atf->correlated_with, "damper_loss.loss_factor");
  EXPECT_FALSE(atf->absorbed.empty());
  ASSERT_EQ(atf->held_values.size(), 1u);
  const double truth = models::LoadModel(kTd + "truth.yaml").parameters.Get("atf_damping.damping");
  EXPECT_NEAR(atf->held_values[0].value_si, truth, 0.15 * truth);
  // applied as its held variant: the loss factor leaves the fit at its nominal 0.22, the ATF
  // damping is fitted to the truth, and the fit is as good as with the loss factor free
  const Stage s2 = ApplyCandidate(s1, *atf, ds, "/tmp/ttfit-diagnosis-test", 2, Options(), /*hold_absorbed=*/true);
  for (const auto& p : s2.config.parameters) EXPECT_NE(p.path, "damper_loss.loss_factor");
  EXPECT_DOUBLE_EQ(s2.model.parameters.Get("damper_loss.loss_factor"), 0.22);
  const double held_atf = s2.model.parameters.Get("damping_damper.damping");
  EXPECT_NEAR(held_atf, truth, 0.15 * truth);
  EXPECT_LE(s2.figures.rms_db, 1.02 * s1.figures.rms_db) << s1.figures.rms_db << " -> " << s2.figures.rms_db;
  ExpectModalTargets(s2, 1, 5);
  EXPECT_NE(s2.calib_text.find("damper_loss.loss_factor held at its start value"), std::string::npos);
  std::printf("scenario 1: knots %.3f / %.3f / %.3f / %.3f Nm, rms %.4f -> %.4f dB; absorbed ATF %.4f Nm/rpm (truth %.4f), "
              "applied with the loss factor held: %.4f Nm/rpm, rms %.4f dB; %.1f + %.1f s\n",
              win.values[0].value_si, win.values[1].value_si, win.values[2].value_si, win.values[3].value_si,
              s0.figures.rms_db, s1.figures.rms_db, atf->held_values[0].value_si / kNmPerRpm, truth / kNmPerRpm,
              held_atf / kNmPerRpm, s2.figures.rms_db, r1.seconds, r2.seconds);
  // a candidate without a held variant is refused
  const Scored* none = nullptr;
  for (const auto& c : r2.candidates) {
    if (c.evaluated && c.correlated_with.empty()) none = &c;
  }
  ASSERT_NE(none, nullptr);
  EXPECT_THROW(ApplyCandidate(s1, *none, ds, "/tmp/ttfit-diagnosis-test", 2, Options(), true), std::invalid_argument);
}

// The simpler effect when the virtual test cannot tell two apart (docs/diagnosis.md): on the
// shipped one-stage TD campaign the sticking split (10 free parameters: a free part, a segment
// held by friction at 2000 rpm only) lowers the BIC of the linear fit more than the friction law
// (6 free), by fitting the describing function's error (dBIC -643.9 against -562.9: within the
// 80 % share, outside the ambiguity window); in the virtual test at both candidates' tones the
// friction law, the truth, fits better (0.089 against 0.101), so it ranks first and the round says
// why. (The catalog is cut to the two for time; the whole catalog gives the same two on top.)
TEST(DiagnosisScenario, TheSimplerEffectRanksFirstWhenTheVirtualTestCannotTellThemApart) {
  const auto& ds = ShippedTd();
  DiagnoseOptions o = Options();
  o.effects = {"speed_friction", "sticking_coils"};
  const Stage s0 = LoadStage(kTd + "calibrate.yaml", ds, o);
  const Round r = DiagnoseStage(s0, ds, o);
  ASSERT_EQ(r.winner, 0) << r.verdict;
  ASSERT_GE(r.candidates.size(), 2u);
  const Scored& w = r.candidates[0];
  const Scored& flexible = r.candidates[1];
  EXPECT_EQ(w.candidate.effect, "speed_friction");
  EXPECT_EQ(flexible.candidate.effect, "sticking_coils");
  EXPECT_TRUE(flexible.plausible) << flexible.implausible;
  EXPECT_LT(flexible.delta_bic, w.delta_bic);  // better in the linear fit
  EXPECT_GT(flexible.fitted_si.size(), w.fitted_si.size());
  ASSERT_TRUE(r.ambiguity.has_value());
  EXPECT_EQ(r.ambiguity->rfind("sticking_coils on damper lowers the BIC of the linear fit more", 0), 0u) << *r.ambiguity;
  EXPECT_NE(w.confirmation.find("confirmed in the virtual test"), std::string::npos) << w.confirmation;
  std::printf("simpler first: speed_friction dBIC %.1f (%zu free) against sticking_coils %.1f (%zu free); %s\n", w.delta_bic,
              w.fitted_si.size(), flexible.delta_bic, flexible.fitted_si.size(), r.ambiguity->c_str());
}

// Scenarios 2 and 8 (ATF damping, and two effects at once): the shipped campaign with the loss
// factor held at its nominal 0.22 (so nothing soaks up the ATF damping). --rounds auto finds
// the friction law, then the damping across the damper, then nothing; the history falls twice.
TEST(DiagnosisScenario, TwoHiddenEffectsAreFoundInTwoRounds) {
  const auto& ds = ShippedTd();
  const std::string calib = testing::scenarios::OneStageCalibWithTheLossHeld();
  ASSERT_EQ(calib.find("damper_loss"), std::string::npos);
  std::vector<Stage> stages = {FitStage(calib, kTd + "calibrate_held_loss.yaml", Read(kTd + "baseline.yaml"),
                                        kTd + "baseline.yaml", ds, Options())};
  std::vector<std::string> found;
  for (int round = 1; round <= 4; ++round) {
    const Round r = DiagnoseStage(stages.back(), ds, Options());
    if (r.winner < 0) break;
    const Scored& w = r.candidates[static_cast<size_t>(r.winner)];
    found.push_back(w.candidate.effect + " on " + w.candidate.target);
    stages.push_back(ApplyCandidate(stages.back(), w, ds, "/tmp/ttfit-diagnosis-test", round, Options()));
    EXPECT_LT(stages.back().figures.rms_db, stages[stages.size() - 2].figures.rms_db);
  }
  ASSERT_EQ(found.size(), 2u);
  EXPECT_EQ(found[0], "speed_friction on damper_fric");
  EXPECT_EQ(found[1], "viscous_damping on pump_turbine-hub");
  // (4) on the final model: with the damping in place the friction knots fall to the truth's
  // (after round 1 alone they are high: the friction stood in for the missing damping)
  const Stage& last = stages.back();
  std::vector<EffectValue> knots;
  std::vector<double> speeds = last.speeds_rpm;  // the knots sit at the test speeds, ascending
  std::sort(speeds.begin(), speeds.end());
  double damping = 0;
  for (size_t i = 0; i < last.fitted_si.size(); ++i) {
    const auto& [name, v] = last.fitted_si[i];
    if (name.rfind("damper_fric.torque[", 0) == 0) {
      EffectValue e;
      e.path = name;
      e.value_si = v;
      e.knot_rpm = speeds.at(knots.size());
      knots.push_back(e);
    }
    if (name == "damping_damper.damping") damping = v;
  }
  ExpectTruthFriction(knots);
  const double truth = models::LoadModel(kTd + "truth.yaml").parameters.Get("atf_damping.damping");
  EXPECT_NEAR(damping, truth, 0.15 * truth);
  std::printf("scenarios 2+8: %s then %s; ATF %.4f Nm/rpm (truth %.4f); knots %.3f / %.3f / %.3f / %.3f Nm; rms",
              found[0].c_str(), found[1].c_str(), damping / kNmPerRpm, truth / kNmPerRpm, knots[0].value_si,
              knots[1].value_si, knots[2].value_si, knots[3].value_si);
  for (const auto& st : stages) std::printf(" %.4f", st.figures.rms_db);
  std::printf(" dB\n");
  EXPECT_GE(stages.front().figures.rms_db / stages.back().figures.rms_db, 5);
  ExpectModalTargets(stages.back(), 1, 5);
  // what was written can be read back: the last CALIB and model fit again to the same cost
  const Stage again = FitStage(stages.back().calib_text, stages.back().calib_source, stages.back().model_text,
                               stages.back().model_source, ds, Options());
  EXPECT_NEAR(again.figures.cost, stages.back().figures.cost, 1e-6 * stages.back().figures.cost);
  const std::string history = HistoryJson(stages);
  EXPECT_NE(history.find("\"revision\": 2"), std::string::npos);
}

// Measurements made by the linear model: a time-domain confirmation has no meaning there.
DiagnoseOptions LinearOptions() {
  DiagnoseOptions o = Options();
  o.confirm = false;
  return o;
}

// A stage of a linear campaign: the shipped CALIB's settings on the baseline model.
Stage LinearStage(const std::string& calib_path, const std::string& model_text, const std::string& model_source,
                  const data::Dataset& ds, const std::string& calib_text = "") {
  return FitStage(calib_text.empty() ? Read(calib_path) : calib_text, calib_path, model_text, model_source, ds,
                  Options());
}

// The stage of a linear scenario (linear_scenarios.hpp): its CALIB on its baseline, fitted to `ds`.
Stage ScenarioStage(const LinearScenario& sc, const data::Dataset& ds) {
  return LinearStage(sc.Dir() + "calibrate.yaml", sc.base_text, sc.Dir() + "baseline.yaml", ds, sc.calib_text);
}

// Scenario 7 (the control): nothing hidden. Measured on the baseline itself.
TEST(DiagnosisScenario, NothingHiddenGivesNoMissingEffect) {
  const LinearScenario sc = testing::scenarios::NothingHidden();
  const data::Dataset ds = testing::scenarios::Campaign(sc);
  const Stage s0 = ScenarioStage(sc, ds);
  const Round r = DiagnoseStage(s0, ds, LinearOptions());
  EXPECT_EQ(r.winner, -1) << r.verdict;
  EXPECT_EQ(r.verdict.rfind("no missing effect found", 0), 0u) << r.verdict;
  EXPECT_GE(r.evaluated, 10);
}

// Scenario 4 (added inertia): the hub carries 0.008 kg m^2 more than the model counts.
TEST(DiagnosisScenario, AddedInertiaOnTheHub) {
  // the CALIB's band widened to 40 Hz: the hub takes part in the rig's upper modes
  const LinearScenario sc = testing::scenarios::AddedInertiaOnTheHub();
  const data::Dataset ds = testing::scenarios::Campaign(sc);
  const Stage s0 = ScenarioStage(sc, ds);
  const Round r = DiagnoseStage(s0, ds, LinearOptions());
  ASSERT_EQ(r.winner, 0) << r.verdict;
  const Scored& w = r.candidates[0];
  EXPECT_EQ(w.candidate.effect, "added_inertia");
  EXPECT_EQ(w.candidate.target, "hub");
  ASSERT_EQ(w.values.size(), 1u);
  EXPECT_NEAR(w.values[0].value_si - w.values[0].baseline_si, 0.008, 0.15 * 0.008);
  const Stage s1 = ApplyCandidate(s0, w, ds, "/tmp/ttfit-diagnosis-test", 1, Options());
  EXPECT_GE(s0.figures.rms_db / s1.figures.rms_db, 5);
  ExpectModalTargets(s1, 1, 5);
  std::printf("scenario 4: added inertia on the hub %.5f kg m^2 (truth 0.008), rms %.4f -> %.4f dB, %.1f s\n",
              w.values[0].value_si - w.values[0].baseline_si, s0.figures.rms_db, s1.figures.rms_db, r.seconds);
}

// Scenario 6 (the dyno's PI speed controller): the baseline has none; the campaign's band
// starts at 0.5 Hz, below the controller's ~1 Hz mode.
TEST(DiagnosisScenario, TheDynoSpeedControllerWhenTheBaselineHasNone) {
  const LinearScenario sc = testing::scenarios::TheDynoSpeedController();
  const models::Model truth = models::LoadModelFromString(sc.truth_text, "truth");
  const data::Dataset ds = testing::scenarios::Campaign(sc);
  const Stage s0 = ScenarioStage(sc, ds);
  const Round r = DiagnoseStage(s0, ds, LinearOptions());
  ASSERT_EQ(r.winner, 0) << r.verdict;
  const Scored& w = r.candidates[0];
  EXPECT_EQ(w.candidate.effect, "speed_controller");
  EXPECT_EQ(w.candidate.target, "dyno");
  ASSERT_EQ(w.values.size(), 2u);
  EXPECT_NEAR(w.values[0].value_si, truth.parameters.Get("speed_control.kp"), 0.15 * truth.parameters.Get("speed_control.kp"));
  EXPECT_NEAR(w.values[1].value_si, truth.parameters.Get("speed_control.ki"), 0.15 * truth.parameters.Get("speed_control.ki"));
  const Stage s1 = ApplyCandidate(s0, w, ds, "/tmp/ttfit-diagnosis-test", 1, Options());
  EXPECT_GE(s0.figures.rms_db / s1.figures.rms_db, 5);
  std::printf("scenario 6: kp %.4g Nm s/rad (truth 8), ki %.4g Nm/rad (truth 80), rms %.4f -> %.4f dB, %.1f s\n",
              w.values[0].value_si, w.values[1].value_si, s0.figures.rms_db, s1.figures.rms_db, r.seconds);
}

// An extra rig DOF (effect 9 of the catalog): the output u-joint is a coupling of 0.3 kg m^2
// between two 19000 Nm/rad parts (in series the 9500 Nm/rad the model has), damped by 5 Nm s/rad,
// which adds a rig mode near 50 Hz; the campaign's band reaches 60 Hz. The winner is rig_dof on
// out_ujoint, its part's inertia, stiffness and damping within 15 % of the truth's.
TEST(DiagnosisScenario, AnExtraRigDofInTheOutputUjoint) {
  const LinearScenario sc = testing::scenarios::AnExtraRigDof();
  const data::Dataset ds = testing::scenarios::Campaign(sc);
  const Stage s0 = ScenarioStage(sc, ds);
  const Round r = DiagnoseStage(s0, ds, LinearOptions());
  ASSERT_EQ(r.winner, 0) << r.verdict;
  const Scored& w = r.candidates[0];
  EXPECT_EQ(w.candidate.effect, "rig_dof");
  EXPECT_EQ(w.candidate.target, "out_ujoint");
  ASSERT_EQ(w.values.size(), 3u);
  EXPECT_NEAR(w.values[0].value_si, 0.3, 0.15 * 0.3) << w.values[0].Text();
  EXPECT_NEAR(w.values[1].value_si, 19000, 0.15 * 19000) << w.values[1].Text();
  EXPECT_NEAR(w.values[2].value_si, 5, 0.15 * 5) << w.values[2].Text();
  const Stage s1 = ApplyCandidate(s0, w, ds, "/tmp/ttfit-diagnosis-test", 1, Options());
  EXPECT_GE(s0.figures.rms_db / s1.figures.rms_db, 5);
  ExpectModalTargets(s1, 1, 5);
  std::printf("rig dof: part %.4g kg m^2 (truth 0.3), %.5g Nm/rad (19000), %.4g Nm s/rad (5), rms %.4f -> %.4f dB, %.1f s\n",
              w.values[0].value_si, w.values[1].value_si, w.values[2].value_si, s0.figures.rms_db, s1.figures.rms_db, r.seconds);
}

// Lash (effect 8 of the catalog): 0.3 deg of play in the output u-joint, a campaign at 20 Nm mean
// and 10 Nm per tone (3-40 Hz), where near the damper mode the dynamic torque through the
// u-joint exceeds the mean and opens the play. The winner is lash on out_ujoint, its backlash
// within 15 % of the truth's.
TEST(DiagnosisScenario, LashInTheOutputUjoint) {
  const LinearScenario sc = testing::scenarios::LashInTheOutputShaft();
  const data::Dataset ds = testing::scenarios::Campaign(sc);
  const Stage s0 = ScenarioStage(sc, ds);
  const Round r = DiagnoseStage(s0, ds, LinearOptions());
  ASSERT_EQ(r.winner, 0) << r.verdict;
  const Scored& w = r.candidates[0];
  EXPECT_EQ(w.candidate.effect, "lash");
  EXPECT_EQ(w.candidate.target, "out_ujoint");
  ASSERT_EQ(w.values.size(), 1u);
  const double b = 0.3 * models::kDegToRad;
  EXPECT_NEAR(w.values[0].value_si, b, 0.15 * b) << w.values[0].Text();
  const Stage s1 = ApplyCandidate(s0, w, ds, "/tmp/ttfit-diagnosis-test", 1, Options());
  EXPECT_GE(s0.figures.rms_db / s1.figures.rms_db, 5);
  ExpectModalTargets(s1, 1, 5);
  std::printf("lash: backlash %.4f deg (truth 0.3), dBIC %.1f, rms %.4f -> %.4f dB, %.1f s\n", w.values[0].value_si / models::kDegToRad,
              w.delta_bic, s0.figures.rms_db, s1.figures.rms_db, r.seconds);
}

// Friction and viscous damping across the damper, both fitted to a campaign at one amplitude
// whose damper has friction only: the test that separates them is another amplitude (friction's
// equivalent damping falls as the amplitude rises, viscous damping's does not).
TEST(DiagnosisScenario, AnotherAmplitudeSeparatesFrictionFromViscousDamping) {
  const std::string truth_text = Read(kTd + "baseline.yaml");
  const std::string base = yaml_patch::RemoveMapEntry(truth_text, "baseline.yaml", {"elements"}, "damper_fric");
  const models::Model truth = models::LoadModelFromString(truth_text, "truth");
  const data::Dataset ds = LinearCampaign(truth, {750, 1250, 1500, 2000}, 3, 16, 0.25, 10);
  const std::string calib = yaml_patch::RemoveMapEntry(Read(kTd + "calibrate.yaml"), "calibrate.yaml", {}, "tables");
  const Stage s0 = LinearStage(kTd + "calibrate.yaml", base, kTd + "baseline.yaml", ds, calib);
  DiagnoseOptions o = LinearOptions();
  o.effects = {"viscous_damping", "coulomb_friction"};
  const Round r = DiagnoseStage(s0, ds, o);
  const Scored* friction = Find(r, "coulomb_friction", "pump_turbine-hub");
  const Scored* viscous = Find(r, "viscous_damping", "pump_turbine-hub");
  ASSERT_TRUE(friction && viscous && friction->evaluated && viscous->evaluated);
  EXPECT_LT(friction->delta_bic, viscous->delta_bic);  // the truth's class fits better
  const std::string test = SeparatingTest(*friction, *viscous);
  EXPECT_NE(test.find("x the dynamic torque"), std::string::npos) << test;
  EXPECT_NE(test.find("separates them"), std::string::npos) << test;
}

// What ApplyCandidate writes from a CALIB in block style with a byte-order mark and CRLF line
// ends, whose table holds a knot: the header goes after the mark with the file's line end, the
// re-knotted table loses its fixed_knots and takes the effect's bounds, the paths point back at
// the campaign from the output folder, and the text parses to the CALIB the refit used.
TEST(DiagnosisApply, WritesABlockStyleCalibWithBomAndCrlfThatParsesBack) {
  const std::string base = Read(kTd + "baseline.yaml");
  const models::Model truth = models::LoadModel(kTd + "truth.yaml");
  const data::Dataset ds = LinearCampaign(truth, {750, 1250, 1500, 2000}, 3, 16, 0.5, 10);
  std::string calib =
      "\xEF\xBB\xBF# block-style CALIB\r\n"
      "model: baseline.yaml\r\n"
      "dataset: ../../../datasets/one_stage_td_locked.h5\r\n"
      "bands: [3, 16]\r\n"
      "parameters:\r\n"
      "  - path: damper.stiffness\r\n"
      "    lower: 8 Nm/deg\r\n"
      "    upper: 25 Nm/deg\r\n"
      "tables:\r\n"
      "  - path: damper_fric.torque\r\n"
      "    fixed_knots: [3000 rpm]\r\n"
      "    upper: 20 Nm\r\n"
      "objective: {magnitude_db: 1, fn: 1000, zeta: 100, mode_band: [5, 16]}\r\n"
      "solver: {multistart: 1, seed: 1, threads: 2}\r\n";
  const Stage s0 = FitStage(calib, kTd + "calibrate_block.yaml", base, kTd + "baseline.yaml", ds, LinearOptions());
  DiagnoseOptions o = LinearOptions();
  o.effects = {"speed_friction"};
  const Round r = DiagnoseStage(s0, ds, o);
  ASSERT_FALSE(r.candidates.empty());
  const Scored& c = r.candidates[0];
  ASSERT_TRUE(c.evaluated) << c.failure;
  const std::string dir = std::string(TTFIT_SOURCE_DIR) + "/build-nonexistent/out";
  const Stage s1 = ApplyCandidate(s0, c, ds, dir, 1, LinearOptions());
  const std::string& t = s1.calib_text;
  EXPECT_EQ(t.rfind("\xEF\xBB\xBF# Written by ttfit diagnose (round 1)", 0), 0u) << t;
  EXPECT_NE(t.find("(750 rpm, 1250 rpm, 1500 rpm, 2000 rpm) and fits every knot\r\n"), std::string::npos) << t;
  EXPECT_EQ(t.find("fixed_knots"), std::string::npos) << t;
  EXPECT_NE(t.find("model: model_r1.yaml\r\n"), std::string::npos) << t;
  EXPECT_NE(t.find("dataset: ../../datasets/one_stage_td_locked.h5\r\n"), std::string::npos) << t;
  const calibration::CalibConfig back = calibration::ParseCalibConfig(t.substr(3), dir + "/calibrate_r1.yaml", dir);
  ASSERT_EQ(back.tables.size(), 1u);
  EXPECT_TRUE(back.tables[0].fixed_knots.empty());
  EXPECT_EQ(back.tables[0].upper.value_or(""), c.candidate.parameters[0].upper);
  EXPECT_EQ(back.parameters.size(), 1u);
  EXPECT_EQ(s1.config.tables[0].prefix, "damper_fric.torque");
}

// Scenario 5 (CPA damping that changes with speed, Tables 5.2-5.4): the absorber's damping
// is 0.001 / 0.004 / 0.0025 / 0.003 Nm s/rad at the four test speeds; the CALIB fits one constant.
// The winner is the CPA damping table on `cpa`, every knot within 15 % of the truth's.
void ExpectCpaDampingTable(const Scored& w, const models::Model& truth) {
  EXPECT_EQ(w.candidate.effect, "cpa_damping");
  EXPECT_EQ(w.candidate.target, "cpa");
  const auto knots = truth.parameters.TableKnots("cpa.damping");
  ASSERT_EQ(w.values.size(), knots.size());
  for (size_t k = 0; k < knots.size(); ++k) {
    const double t = truth.parameters[knots[k]];
    EXPECT_NEAR(w.values[k].value_si, t, 0.15 * t) << w.values[k].path;
  }
}

TEST(DiagnosisScenario, CpaDampingTableOverSpeed) {
  const LinearScenario sc = testing::scenarios::CpaDampingTableOverSpeed();
  const models::Model truth = models::LoadModelFromString(sc.truth_text, "truth");
  const data::Dataset ds = testing::scenarios::Campaign(sc);
  const Stage s0 = ScenarioStage(sc, ds);
  const Round r = DiagnoseStage(s0, ds, LinearOptions());
  ASSERT_EQ(r.winner, 0) << r.verdict;
  const Scored& w = r.candidates[0];
  ExpectCpaDampingTable(w, truth);
  const Stage s1 = ApplyCandidate(s0, w, ds, "/tmp/ttfit-diagnosis-test", 1, Options());
  EXPECT_GE(s0.figures.rms_db / s1.figures.rms_db, 5);
  std::printf("scenario 5: CPA damping %.4g / %.4g / %.4g / %.4g Nm s/rad (truth 0.001 / 0.004 / 0.0025 / 0.003), "
              "rms %.4f -> %.4f dB, %.1f s\n",
              w.values[0].value_si, w.values[1].value_si, w.values[2].value_si, w.values[3].value_si, s0.figures.rms_db,
              s1.figures.rms_db, r.seconds);
}

// Scenario 5 on shipped time-domain data (chapter 5's build D, configs/campaigns/cpa_pinned_damper):
// the baseline is a variant of the pinned-damper build (one CPA damping), diagnosed as the whole
// model it stands for; the CPA damping table of Table 5.4 ranks first, every knot within 15 %, and
// the fit of the applied model falls below half the baseline's rms.
TEST(DiagnosisScenario, CpaDampingTableOnTheShippedPinnedDamperBuild) {
  const std::string dir = std::string(TTFIT_SOURCE_DIR) + "/configs/campaigns/cpa_pinned_damper/";
  const data::Dataset ds = data::ReadDataset(std::string(TTFIT_SOURCE_DIR) + "/datasets/cpa_pinned_damper.h5");
  const Stage s0 = LoadStage(dir + "calibrate.yaml", ds, Options());
  EXPECT_EQ(s0.model_text.find("\nbase:"), std::string::npos) << "the variant is patched written out in full";
  const Round r = DiagnoseStage(s0, ds, Options());
  ASSERT_EQ(r.winner, 0) << r.verdict;
  const Scored& w = r.candidates[0];
  EXPECT_LT(w.delta_bic, -100);
  ExpectCpaDampingTable(w, models::LoadModel(dir + "truth.yaml"));
  const Stage s1 = ApplyCandidate(s0, w, ds, "/tmp/ttfit-diagnosis-test", 1, Options());
  EXPECT_GE(s0.figures.rms_db / s1.figures.rms_db, 2);
  std::printf("scenario 5 (shipped build D): CPA damping %.4g / %.4g / %.4g / %.4g Nm s/rad (truth 0.001 / 0.003 / 0.002 / "
              "0.003), dBIC %.1f, rms %.4f -> %.4f dB, %.1f s\n",
              w.values[0].value_si, w.values[1].value_si, w.values[2].value_si, w.values[3].value_si, w.delta_bic,
              s0.figures.rms_db, s1.figures.rms_db, r.seconds);
}

// CPA friction from the amplitude dependence of the notch (chapter 5, Figure 5.18), on the
// shipped time-domain campaign configs/campaigns/cpa_amplitude (build D at three dynamic torques
// per speed; the truth hides 0.005 Nm of pendulum friction): the viscous baseline misses most at
// the lowest torque, `cpa_friction` ranks first with the truth's friction within 5 % and the
// applied model's rms falls by 5x. The friction-free control (the same plan, tones, torques and
// baseline, measured on the truth without its friction through the describing function, 0.1 %
// noise) proposes no missing effect at all.
TEST(DiagnosisScenario, CpaFrictionFromTheAmplitudeCampaignAndNoneOnTheFrictionFreeControl) {
  const std::string dir = std::string(TTFIT_SOURCE_DIR) + "/configs/campaigns/cpa_amplitude/";
  const data::Dataset ds = data::ReadDataset(std::string(TTFIT_SOURCE_DIR) + "/datasets/cpa_amplitude.h5");
  const Stage s0 = LoadStage(dir + "calibrate.yaml", ds, Options());
  const Round r = DiagnoseStage(s0, ds, Options());
  ASSERT_EQ(r.winner, 0) << r.verdict;
  const Scored& w = r.candidates[0];
  EXPECT_EQ(w.candidate.effect, "cpa_friction");
  EXPECT_EQ(w.candidate.target, "cpa");
  EXPECT_LT(w.delta_bic, -100);
  ASSERT_EQ(w.values.size(), 1u);
  const std::string truth_text = Read(dir + "truth.yaml");
  const double truth_friction = models::LoadModelFromString(truth_text, dir + "truth.yaml").parameters.Get("cpa.friction");
  EXPECT_NEAR(w.values[0].value_si, truth_friction, 0.05 * truth_friction);
  const Stage s1 = ApplyCandidate(s0, w, ds, "/tmp/ttfit-diagnosis-test", 1, Options());
  EXPECT_GE(s0.figures.rms_db / s1.figures.rms_db, 5) << s0.figures.rms_db << " -> " << s1.figures.rms_db;
  std::printf("CPA friction: %.5f Nm (truth %.5f), dBIC %.1f, rms %.3f -> %.3f dB, %.1f s\n", w.values[0].value_si, truth_friction,
              w.delta_bic, s0.figures.rms_db, s1.figures.rms_db, r.seconds);

  const std::string free_text = yaml_patch::RemoveMapEntry(
      yaml_patch::RemoveMapEntry(truth_text, "truth.yaml", {"elements", "cpa"}, "friction"), "truth.yaml", {"elements", "cpa"},
      "slip_speed");
  data::Dataset control = ct::WithModelTtfrf(ds, models::LoadModelFromString(free_text, dir + "truth.yaml"));
  std::mt19937_64 rng(1);
  std::normal_distribution<double> noise(0, 0.001);
  for (auto& p : control.points) {
    for (double& m : p.ttfrf) m *= 1 + noise(rng);
  }
  const Stage c0 = LoadStage(dir + "calibrate.yaml", control, Options());
  const Round rc = DiagnoseStage(c0, control, Options());
  EXPECT_EQ(rc.winner, -1) << rc.verdict;
  const Scored* cf = Find(rc, "cpa_friction", "cpa");
  ASSERT_NE(cf, nullptr);
  EXPECT_GT(cf->delta_bic, -10) << "the control has no friction to find";
  std::printf("control: %s; cpa_friction dBIC %+.1f\n", rc.verdict.c_str(), cf->delta_bic);
}

// Scenario 3 (stiffening with speed, the one-stage CD failure of Table 3.8): the damper's
// stiffness rises 15 -> 19 Nm/deg over the test speeds; the model has a constant one.
TEST(DiagnosisScenario, StiffnessThatRisesWithSpeed) {
  const LinearScenario sc = testing::scenarios::StiffnessThatRisesWithSpeed();
  const models::Model truth = models::LoadModelFromString(sc.truth_text, "truth");
  const data::Dataset ds = testing::scenarios::Campaign(sc);
  const Stage s0 = ScenarioStage(sc, ds);
  // (1) a constant stiffness cannot follow: the model's fn is high at the lowest speed and low
  // at the highest (+3.5 % and -4.7 %)
  ASSERT_TRUE(s0.figures.modal.front().fn_error_pct && s0.figures.modal.back().fn_error_pct);
  EXPECT_GT(*s0.figures.modal.front().fn_error_pct, 1.0);
  EXPECT_LT(*s0.figures.modal.back().fn_error_pct, -1.0);
  const Round r = DiagnoseStage(s0, ds, LinearOptions());
  ASSERT_EQ(r.winner, 0) << r.verdict;
  const Scored& w = r.candidates[0];
  EXPECT_EQ(w.candidate.effect, "speed_stiffness");
  EXPECT_EQ(w.candidate.target, "damper");
  const auto knots = truth.parameters.TableKnots("damper.stiffness");
  ASSERT_EQ(w.values.size(), knots.size());
  for (size_t k = 0; k < knots.size(); ++k) {
    const double t = truth.parameters[knots[k]];
    EXPECT_NEAR(w.values[k].value_si, t, 0.15 * t) << w.values[k].path;
  }
  // and it rises as the truth does: 4 Nm/deg from 750 to 2000 rpm, within 15 %
  const double rise = truth.parameters[knots.back()] - truth.parameters[knots.front()];
  EXPECT_NEAR(w.values.back().value_si - w.values.front().value_si, rise, 0.15 * rise);
  std::printf("scenario 3: damper stiffness %.3f / %.3f / %.3f / %.3f Nm/deg (truth 15 / 16 / 17 / 19), %.1f s\n",
              w.values[0].value_si * models::kDegToRad, w.values[1].value_si * models::kDegToRad,
              w.values[2].value_si * models::kDegToRad, w.values[3].value_si * models::kDegToRad, r.seconds);
  const Stage s1 = ApplyCandidate(s0, w, ds, "/tmp/ttfit-diagnosis-test", 1, Options());
  EXPECT_GE(s0.figures.rms_db / s1.figures.rms_db, 5);
  ExpectModalTargets(s1, 1, 5);
  std::printf("scenario 3: rms %.4f -> %.4f dB\n", s0.figures.rms_db, s1.figures.rms_db);
}

// Scenario 3 under the law (k (1 + a (speed / 2000 rpm)^2), a = 0.3, 14 Nm/deg at rest). In
// sample the speed table's four knots (one per test speed) fit as well as the law's two
// parameters (dBIC -2102.6 against -2102.1: the knots also fit each speed's fn-extraction noise,
// which the fn term weighs heavily); leaving each speed out, the law predicts it and the table
// does not, so the law ranks first and the table is named as the ambiguous runner-up. Its values
// come out within 15 % of the truth, and applied, the error falls to the noise.
TEST(DiagnosisScenario, StiffeningLawOverSpeed) {
  const LinearScenario sc = testing::scenarios::StiffeningLawOnTheDamper();
  const data::Dataset ds = testing::scenarios::Campaign(sc);
  const Stage s0 = ScenarioStage(sc, ds);
  ASSERT_TRUE(s0.figures.modal.front().fn_error_pct && s0.figures.modal.back().fn_error_pct);
  EXPECT_GT(*s0.figures.modal.front().fn_error_pct, 1.0);
  EXPECT_LT(*s0.figures.modal.back().fn_error_pct, -1.0);
  const Round r = DiagnoseStage(s0, ds, LinearOptions());
  ASSERT_EQ(r.winner, 0) << r.verdict;
  const Scored& w = r.candidates[0];
  EXPECT_EQ(w.candidate.effect, "stiffening_law");
  EXPECT_EQ(w.candidate.target, "damper");
  ASSERT_EQ(w.values.size(), 1u);  // the CALIB frees the stiffness already
  EXPECT_EQ(w.values[0].path, "damper.stiffening.a");
  EXPECT_NEAR(w.values[0].value_si, 0.3, 0.15 * 0.3);
  ASSERT_GE(r.candidates.size(), 2u);
  const Scored& table = r.candidates[1];
  EXPECT_EQ(table.candidate.effect, "speed_stiffness");
  EXPECT_EQ(table.candidate.target, "damper");
  ASSERT_TRUE(r.ambiguity) << r.verdict;
  EXPECT_NE(r.ambiguity->find("speed_stiffness on damper explains the tested speeds about as well"), std::string::npos)
      << *r.ambiguity;
  ASSERT_TRUE(w.loso && w.loso->ok() && table.loso && table.loso->ok() && r.stage_loso && r.stage_loso->ok());
  EXPECT_LT(w.loso->rss, 0.5 * table.loso->rss);
  EXPECT_LT(w.loso->rss, 0.5 * r.stage_loso->rss);
  const Stage s1 = ApplyCandidate(s0, w, ds, "/tmp/ttfit-diagnosis-test", 1, Options());
  EXPECT_GE(s0.figures.rms_db / s1.figures.rms_db, 5);
  ExpectModalTargets(s1, 1, 5);
  const double k0 = s1.model.parameters.Get("damper.stiffness");
  EXPECT_NEAR(k0, 14 / models::kDegToRad, 0.15 * 14 / models::kDegToRad);
  std::printf("stiffening law: a %.4f (truth 0.3), k %.3f Nm/deg (truth 14), dBIC %.1f (table %.1f), leave-one-speed-out RSS "
              "%.4g (table %.4g, calibrated %.4g), rms %.4f -> %.4f dB, %.1f s\n",
              w.values[0].value_si, k0 * models::kDegToRad, w.delta_bic, table.delta_bic, w.loso->rss, table.loso->rss,
              r.stage_loso->rss, s0.figures.rms_db, s1.figures.rms_db, r.seconds);
}

// Chapter 4 (reflected flow inertia of an open converter): the shipped open_tc_a campaign, a
// time-domain tri-tone virtual test of the truth (converter A with 0.015 kg m^2 of flow inertia
// on the turbine at SR 0, vanishing at SR 0.95). The baseline's damper mode is too high at low
// SR only; diagnosis ranks the flow inertia on the turbine first and quantifies it within 15 %;
// applied, the rms falls to the virtual test's own floor against the linear model (the truth
// itself: 0.34 dB) and every fn to within 1 %. Confirmation in the virtual test is left out here
// (it takes minutes; `ttfit diagnose` does it: time-domain cost -98 %).
// Converters B and C (two-stage turbine dampers, K 50 rpm/sqrt(Nm) apart) hide the same flow
// inertia. Their catalog here is the inertia, damping and speed-stiffness candidates (the
// runner-up on A is the speed-dependent stiffness of the damper, which over rpm can mimic an
// inertia falling with SR); the friction candidates, left out for time, rank far below on the
// full catalog (`ttfit diagnose configs/campaigns/open_tc_b/calibrate.yaml`: flow inertia
// dBIC -711, speed stiffness -688, the best friction +4.8).
void ExpectFlowInertiaOnTheTurbine(const std::string& campaign, const std::vector<std::string>& effects, double fn_pct) {
  SCOPED_TRACE(campaign);
  const std::string dir = std::string(TTFIT_SOURCE_DIR) + "/configs/campaigns/" + campaign + "/";
  const data::Dataset ds = data::ReadDataset(std::string(TTFIT_SOURCE_DIR) + "/datasets/" + campaign + ".h5");
  DiagnoseOptions o = Options();
  o.confirm = false;
  o.effects = effects;
  const Stage s0 = LoadStage(dir + "calibrate.yaml", ds, o);
  ASSERT_TRUE(s0.figures.modal[0].fn_error_pct);
  EXPECT_GT(*s0.figures.modal[0].fn_error_pct, 2.0);  // SR 0.2: the damper mode too high
  const Round r = DiagnoseStage(s0, ds, o);
  ASSERT_EQ(r.winner, 0) << r.verdict;
  const Scored& w = r.candidates[0];
  EXPECT_EQ(w.candidate.effect, "flow_inertia");
  EXPECT_EQ(w.candidate.target, "turbine");
  const models::Model truth = models::LoadModel(dir + "truth.yaml");
  ASSERT_EQ(w.values.size(), 2u);
  const double j0 = truth.parameters.Get("flow.inertia"), sr0 = truth.parameters.Get("flow.vanishing_speed_ratio");
  EXPECT_NEAR(w.values[0].value_si, j0, 0.15 * j0);
  EXPECT_NEAR(w.values[1].value_si, sr0, 0.05 * sr0);
  const Stage s1 = ApplyCandidate(s0, w, ds, "/tmp/ttfit-diagnosis-test-" + campaign, 1, o);
  EXPECT_GE(s0.figures.rms_db / s1.figures.rms_db, 2.5) << s0.figures.rms_db << " -> " << s1.figures.rms_db;
  EXPECT_LT(s1.figures.rms_db, 0.4);  // the truths' own floors against their data: 0.31-0.36 dB
  for (const auto& m : s1.figures.modal) {
    ASSERT_TRUE(m.fn_error_pct) << m.id;
    EXPECT_LE(std::abs(*m.fn_error_pct), fn_pct) << m.id;
  }
  std::printf("%s: flow inertia %.5f kg m^2 (truth %.3f), vanishing at SR %.3f (truth %.2f), rms %.3f -> %.3f dB, %.1f s\n",
              campaign.c_str(), w.values[0].value_si, j0, w.values[1].value_si, sr0, s0.figures.rms_db, s1.figures.rms_db,
              r.seconds);
}

// A on the whole catalog (speed_stiffness on the damper comes second; every fn within 0.2 %
// after), B and C on the inertia, damping and speed-stiffness candidates (within 2 %, the
// issue's bound on the damper mode after diagnosis).
const std::vector<std::string> kNoFriction = testing::scenarios::OpenConverterCandidates();
TEST(DiagnosisScenario, FlowInertiaOnTheTurbineOfTheOpenConverter) { ExpectFlowInertiaOnTheTurbine("open_tc_a", {}, 1.0); }
TEST(DiagnosisScenario, FlowInertiaOnTheTurbineOfOpenConverterB) { ExpectFlowInertiaOnTheTurbine("open_tc_b", kNoFriction, 2.0); }
TEST(DiagnosisScenario, FlowInertiaOnTheTurbineOfOpenConverterC) { ExpectFlowInertiaOnTheTurbine("open_tc_c", kNoFriction, 2.0); }

// The control case of chapter 4: converter D (conventional damper, no damper mode in open mode)
// hides no effect. From its calibrated baseline (the K knots at SR 0.85 and 0.93 fitted) the
// inertia and damping candidates, flow inertia on either member included, find nothing: none
// lowers the BIC, so no effect is proposed. (The friction candidates, left out here for time,
// find nothing either: `ttfit diagnose configs/campaigns/open_tc_d/calibrate.yaml`, 18
// candidates, best dBIC +5.1, 242 s.)
TEST(DiagnosisScenario, NoFlowInertiaOnTheConventionalDamperConverter) {
  const std::string dir = std::string(TTFIT_SOURCE_DIR) + "/configs/campaigns/open_tc_d/";
  const data::Dataset ds = data::ReadDataset(std::string(TTFIT_SOURCE_DIR) + "/datasets/open_tc_d.h5");
  DiagnoseOptions o = Options();
  o.confirm = false;
  o.effects = {"flow_inertia", "added_inertia", "viscous_damping"};
  const Stage s0 = LoadStage(dir + "calibrate.yaml", ds, o);
  const Round r = DiagnoseStage(s0, ds, o);
  EXPECT_LT(r.winner, 0) << r.verdict;
  int flow = 0;
  for (const Scored& c : r.candidates) {
    if (c.candidate.effect != "flow_inertia") continue;
    ++flow;
    EXPECT_GT(c.delta_bic, 0) << c.candidate.target;  // worse than the calibrated baseline
  }
  EXPECT_EQ(flow, 2);  // on the pump and on the turbine
}

// Converter D's baseline with the catalogue K curve held (the CALIB frees only the fluid lag):
// the converter-curve candidate frees the K knots and wins; the knots the data see (SR 0.85 and
// 0.93, between the test points' SR 0.8-0.95) come back within 1.5 % of the truth, and the
// rms falls from 0.74 to 0.38 dB (the truth's own against its tri-tone data: 0.43 dB; the
// four other free knots take up some of the describing function's bias).
TEST(DiagnosisScenario, ConverterCurvesRecoverTheCapacityFactorOfConverterD) {
  const std::string dir = std::string(TTFIT_SOURCE_DIR) + "/configs/campaigns/open_tc_d/";
  const data::Dataset ds = data::ReadDataset(std::string(TTFIT_SOURCE_DIR) + "/datasets/open_tc_d.h5");
  const std::string calib = testing::scenarios::OpenTcDCalibWithTheKCurveHeld();
  DiagnoseOptions o = Options();
  o.confirm = false;
  o.effects = {"converter_curves", "flow_inertia", "added_inertia"};
  const Stage s0 = FitStage(calib, dir + "calibrate_held_k.yaml", Read(dir + "baseline.yaml"), dir + "baseline.yaml", ds, o);
  const Round r = DiagnoseStage(s0, ds, o);
  ASSERT_EQ(r.winner, 0) << r.verdict;
  const Scored& w = r.candidates[0];
  EXPECT_EQ(w.candidate.effect, "converter_curves");
  EXPECT_EQ(w.candidate.target, "converter.capacity_factor");
  const models::Model truth = models::LoadModel(dir + "truth.yaml");
  int checked = 0;
  for (const auto& v : w.values) {
    if (v.path != "converter.capacity_factor[3]" && v.path != "converter.capacity_factor[4]") continue;
    ++checked;
    EXPECT_NEAR(v.value_si / truth.parameters.Get(v.path), 1.0, 0.015) << v.path;
  }
  EXPECT_EQ(checked, 2);
  const Stage s1 = ApplyCandidate(s0, w, ds, "/tmp/ttfit-diagnosis-test-open_tc_d", 1, o);
  EXPECT_LT(s1.figures.rms_db, 0.45) << s0.figures.rms_db << " -> " << s1.figures.rms_db;
  std::printf("open_tc_d, K held: converter_curves first (dBIC %.1f), rms %.3f -> %.3f dB\n", w.delta_bic, s0.figures.rms_db,
              s1.figures.rms_db);
}


// Scenario 13 (arc-spring coils that stick, dissertation section 3.5.4) on the shipped
// one_stage_cd_locked campaign and CALIB: its truth splits the 4.5 Nm/deg spring into a free part
// (11 Nm/deg) and two segments (13.75 and 17 Nm/deg) that friction holds one after the other as
// speed rises, and its time-domain data fail the baseline at every speed (a single stiffness,
// rms 1.3 dB; no modal peak at 1500 and 2000 rpm). Round 1 splits the damper spring once
// (sticking_coils first, far ahead of the stiffening forms that only follow fn); round 2 splits
// again. What the data identify lands within 10 % of the truth (the linear mode's describing
// function on time-domain data: the hand-written model of calibrate_effects.yaml, fitted
// linearly, lands within 4 %): the free part (11 Nm/deg) after each round and, after round 1,
// the segment as the series of the two stuck parts (7.6 Nm/deg). The parts of the second split
// are not compared: its friction may hold a part of the first segment (a nesting the truth does
// not have), and the two splits tie. The rms falls over 2.5x and then 5x.
TEST(DiagnosisScenario, StickingCoilsOnTheShippedOneStageCd) {
  const std::string dir = std::string(TTFIT_SOURCE_DIR) + "/configs/campaigns/one_stage_cd_locked/";
  const data::Dataset ds = data::ReadDataset(std::string(TTFIT_SOURCE_DIR) + "/datasets/one_stage_cd_locked.h5");
  const models::Model truth = models::LoadModel(dir + "truth.yaml");
  const auto k = [&](const char* path) { return truth.parameters.Get(path); };
  const double k_free = k("damper.stiffness"), k_a = k("damper_stick.stiffness"), k_b = k("damper_stick2.stiffness");
  const Stage s0 = LoadStage(dir + "calibrate.yaml", ds, Options());
  ASSERT_EQ(s0.figures.rms_db_per_point.size(), 4u);
  EXPECT_GT(s0.figures.rms_db_per_point[3], 1.5);  // (1) 2000 rpm: 1.72 dB
  const Round r1 = DiagnoseStage(s0, ds, Options());
  ASSERT_EQ(r1.winner, 0) << r1.verdict;
  const Scored& w1 = r1.candidates[0];
  EXPECT_EQ(w1.candidate.effect, "sticking_coils");  // (2)
  EXPECT_EQ(w1.candidate.target, "damper");
  EXPECT_LT(w1.delta_bic, -200);
  for (const auto* other : {"speed_stiffness", "stiffening_law"}) {
    const Scored* o = Find(r1, other, "damper");
    ASSERT_NE(o, nullptr) << other;
    EXPECT_GT(o->delta_bic, w1.delta_bic + 100) << other;
  }
  const Stage s1 = ApplyCandidate(s0, w1, ds, "/tmp/ttfit-diagnosis-test-cd", 1, Options());
  EXPECT_GE(s0.figures.rms_db / s1.figures.rms_db, 2.5) << s0.figures.rms_db << " -> " << s1.figures.rms_db;
  // (4) what the data identify: the free part (all the stiffness left when the coils are stuck,
  // at 2000 rpm) and, with one split, the segment as the truth's two stuck parts in series
  const double series = 1 / (1 / k_a + 1 / k_b);
  const double free1 = s1.model.parameters.Get("damper.stiffness"), seg1 = s1.model.parameters.Get("damper_stuck.stiffness");
  EXPECT_NEAR(free1, k_free, 0.10 * k_free);
  EXPECT_NEAR(seg1, series, 0.10 * series);
  const Round r2 = DiagnoseStage(s1, ds, Options());
  ASSERT_EQ(r2.winner, 0) << r2.verdict;
  const Scored& w2 = r2.candidates[0];
  EXPECT_EQ(w2.candidate.effect, "sticking_coils");  // a second split (of the free part or of the segment: they tie)
  const Stage s2 = ApplyCandidate(s1, w2, ds, "/tmp/ttfit-diagnosis-test-cd", 2, Options());
  EXPECT_GE(s0.figures.rms_db / s2.figures.rms_db, 5) << s0.figures.rms_db << " -> " << s2.figures.rms_db;
  const double free2 = s2.model.parameters.Get("damper.stiffness");
  EXPECT_NEAR(free2, k_free, 0.10 * k_free);
  std::printf("scenario 13: rms %.3f -> %.3f -> %.3f dB; free part %.2f then %.2f Nm/deg (truth 11), segment %.2f Nm/deg "
              "(truth's two in series 7.60); round 2 splits %s; %.1f + %.1f s\n",
              s0.figures.rms_db, s1.figures.rms_db, s2.figures.rms_db, free1 * models::kDegToRad, free2 * models::kDegToRad,
              seg1 * models::kDegToRad, w2.candidate.target.c_str(), r1.seconds, r2.seconds);
}

}  // namespace
}  // namespace ttfit::diagnosis
