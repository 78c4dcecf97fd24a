// Calibration scenarios: the shipped one_stage_td_locked campaign fitted with the model that
// contains its true effect classes (issue goals: fn < 1 %, zeta < 5 % at every speed, friction
// knots within 10 % of the truth); fitting never opens a truth file; time mode recovers the same
// parameters as linear mode on a small linear case (dyno_2dof, a 3-record inline plan).
// Only these tests read configs/campaigns/one_stage_td_locked/truth.yaml, to score results.
#include "estimation/calibration/calibration.hpp"
#include "estimation/data/dataset.hpp"
#include "estimation/signal/test_plan.hpp"
#include "models/assembly.hpp"
#include "models/linear.hpp"
#include "models/model_loader.hpp"
#include "models/units.hpp"

#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

namespace ttfit::calibration {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

const std::string kCampaign = std::string(TTFIT_SOURCE_DIR) + "/configs/campaigns/one_stage_td_locked";

// ---------------------------------------------------------------- (a) shipped campaign
TEST(CalibrationScenario, OneStageTdLockedWithTrueEffectClassesMeetsTheIssueGoals) {
  const CalibConfig cfg = LoadCalibConfig(kCampaign + "/calibrate_effects.yaml");
  if (!fs::exists(cfg.dataset_path)) GTEST_SKIP() << "dataset not built: " << cfg.dataset_path;
  CalibConfig c = cfg;
  c.solver.progress = false;
  const Problem p(c, models::LoadModel(c.model_path), data::ReadDataset(c.dataset_path));
  const FitResult r = RunFit(p);
  ASSERT_TRUE(r.converged) << r.termination;
  ASSERT_EQ(r.modal.size(), 4u);
  for (const auto& m : r.modal) {
    ASSERT_TRUE(m.fn_error_pct && m.zeta_error_pct) << m.id;
    EXPECT_LT(std::abs(*m.fn_error_pct), 1.0) << m.id;
    EXPECT_LT(std::abs(*m.zeta_error_pct), 5.0) << m.id;
  }
  // Score against the truth (the test, not the fit, reads it).
  const models::Model truth = models::LoadModel(kCampaign + "/truth.yaml");
  const auto& tps = truth.parameters;
  auto truth_knot = [&](double x_rad_s) {
    for (int k : tps.TableKnots("damper_fric.torque")) {
      if (std::abs(*tps.info(k).table_x - x_rad_s) < 1e-6) return tps[k];
    }
    ADD_FAILURE() << "no truth knot at " << x_rad_s / models::kRpmToRadPerS << " rpm";
    return std::numeric_limits<double>::quiet_NaN();
  };
  int knots = 0;
  for (size_t j = 0; j < p.parameters().size(); ++j) {
    const auto& fp = p.parameters()[j];
    const double v = r.value_si[j];
    if (fp.table_x) {
      const double t = truth_knot(*fp.table_x);
      // 10 % of the truth; where the truth is 0 Nm (750 rpm), 0.05 Nm absolute
      const double tol = t > 0 ? 0.1 * t : 0.05;
      EXPECT_NEAR(v, t, tol) << fp.name << " at " << *fp.table_x / models::kRpmToRadPerS << " rpm";
      std::printf("%s: fitted %.4f Nm, truth %.4f Nm\n", fp.name.c_str(), v, t);
      ++knots;
    } else {
      const double t = tps.Get(fp.name);
      const double tol = fp.name == "damper.stiffness" ? 0.01 : 0.10;
      EXPECT_NEAR(v / t, 1.0, tol) << fp.name;
      std::printf("%s: fitted %.6g, truth %.6g (SI)\n", fp.name.c_str(), v, t);
    }
  }
  EXPECT_EQ(knots, 4);
  std::printf("%s", FormatSummary(p, r).c_str());
}

// ---------------------------------------------------------------- (b) no truth file is read
TEST(CalibrationTruth, CalibPointingAtATruthFileIsRefusedBeforeAnythingIsRead) {
  const fs::path dir = fs::temp_directory_path() / "ttfit_calib_truth_test";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string body = "dataset: d.h5\nparameters: [{path: damper.stiffness, lower: 8 Nm/deg, upper: 25 Nm/deg}]\n";
  {
    std::ofstream(dir / "calib.yaml") << "model: " << kCampaign << "/one_stage.truth.yaml\n" << body;
    std::ofstream(dir / "calib_ds.yaml") << "model: m.yaml\ndataset: ../datasets/one_stage_td_locked.truth.yaml\n"
                                         << "parameters: [{path: a, lower: 1, upper: 2}]\n";
    std::ofstream(dir / "calib_init.yaml") << "model: m.yaml\n" << body << "initial_from: fit.truth.yaml\n";
    std::ofstream(dir / "calib_plan.yaml") << "model: m.yaml\n" << body << "plan: p.truth.yaml\nmode: time\n";
  }
  for (const char* f : {"calib.yaml", "calib_ds.yaml", "calib_init.yaml", "calib_plan.yaml"}) {
    try {
      LoadCalibConfig((dir / f).string());
      ADD_FAILURE() << f << " accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_THAT(std::string(e.what()), HasSubstr("is a truth sidecar; fitting never reads truth files")) << f;
    }
  }
  try {
    LoadCalibConfig((dir / "x.truth.yaml").string());
    ADD_FAILURE() << "a CALIB named *.truth.yaml accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(std::string(e.what()), HasSubstr("truth sidecar"));
  }
  // The CLI maps it to exit 2 with the one-line reason.
  const std::string bin = TTFIT_BINARY;
  if (fs::exists(bin)) {
    const std::string cmd = fmt::format("'{}' fit '{}' --out '{}' --quiet > '{}' 2>&1", bin, (dir / "calib.yaml").string(),
                                        (dir / "out").string(), (dir / "log.txt").string());
    const int rc = std::system(cmd.c_str());
    EXPECT_EQ(WEXITSTATUS(rc), 2);
    std::stringstream log;
    log << std::ifstream(dir / "log.txt").rdbuf();
    EXPECT_THAT(log.str(), HasSubstr("is a truth sidecar")) << log.str();
    EXPECT_FALSE(fs::exists(dir / "out" / "fit.json"));
  }
}

TEST(CalibrationTruth, FittingSourcesOpenNoTruthFile) {
  // Every code line (comments stripped) of the fitting code that mentions "truth" must be the
  // refusal itself (RejectTruthFile, its suffix and its message).
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(std::string(TTFIT_SOURCE_DIR) + "/estimation/calibration")) {
    files.push_back(e.path());
  }
  files.push_back(std::string(TTFIT_SOURCE_DIR) + "/cli/cmd_fit.cpp");
  ASSERT_GE(files.size(), 6u);
  int refusals = 0;
  for (const auto& f : files) {
    std::ifstream in(f);
    std::string line;
    int n = 0;
    while (std::getline(in, line)) {
      ++n;
      const auto c = line.find("//");
      std::string code = c == std::string::npos ? line : line.substr(0, c);
      std::string lower = code;
      std::transform(lower.begin(), lower.end(), lower.begin(), [](unsigned char ch) { return std::tolower(ch); });
      if (lower.find("truth") == std::string::npos) continue;
      const bool allowed = code.find("RejectTruthFile") != std::string::npos ||
                           code.find("\".truth.yaml\"") != std::string::npos ||
                           code.find("is a truth sidecar; fitting never reads truth files") != std::string::npos;
      EXPECT_TRUE(allowed) << f.filename().string() << ":" << n << ": " << line;
      refusals += code.find("RejectTruthFile(") != std::string::npos;
    }
  }
  EXPECT_GE(refusals, 5);  // definition + CALIB, model, dataset, plan, initial_from checks
}

// ---------------------------------------------------------------- (c) time mode == linear mode
data::Dataset SynthesizeAt(const models::Model& m, const std::vector<double>& f) {
  data::Dataset ds;
  ds.hardware = "synthetic";
  data::MeasuredPoint p;
  p.id = "0rpm";
  p.output_speed_rpm = 0;
  p.mean_torque_Nm = 0;
  p.dynamic_torque_Nm = 10;
  const models::Assembly a(*m.network, m.parameters.values(), {0, 0, 10});
  const models::Ttfrf t = models::ComputeTtfrf(a, f);
  p.frequency_Hz = f;
  p.ttfrf = t.magnitude;
  p.phase_deg = t.phase_deg;
  p.coherence.assign(f.size(), 1.0);
  ds.points.push_back(std::move(p));
  return ds;
}

TEST(CalibrationTimeMode, Dyno2DofTimeFitRecoversTheLinearFit) {
  const auto t0 = std::chrono::steady_clock::now();
  const std::string model_path = std::string(TTFIT_SOURCE_DIR) + "/configs/models/dyno_2dof.yaml";
  // 9 tones around the 22.2 Hz shaft mode in 3 records of 3 tones; the plan point has another
  // label than the data point, so it is matched by speed/mean torque/amplitude.
  const signal::TestPlan plan = signal::ParseTestPlan(R"(name: dyno_short
sampling: {fs: 256 Hz, settle: 1 s, record: 2 s}
spectral: {df: 0.5 Hz, overlap: 0.5, window: hann}
frequencies: [16 Hz, 18 Hz, 20 Hz, 21 Hz, 22 Hz, 22.5 Hz, 23 Hz, 24 Hz, 26 Hz]
excitation: {tones_per_record: 3, phases: random, seed: 7}
points: [{speed: 0 rpm, mean_torque: 0 Nm, amplitude: 10 Nm, label: idle}]
)",
                                                      "dyno_short.yaml");
  ASSERT_EQ(plan.records.size(), 3u);
  const models::Model truth = models::LoadModel(model_path);
  const data::Dataset ds = SynthesizeAt(truth, plan.frequencies_Hz);
  CalibConfig c;
  c.source = "calib.yaml";
  c.model_path = model_path;
  c.dataset_path = "synthetic.h5";
  c.solver.progress = false;
  ParameterConfig k, d;
  k.path = "shaft.stiffness", k.initial = "1200 Nm/rad", k.lower = "900 Nm/rad", k.upper = "1700 Nm/rad";
  d.path = "shaft.damping", d.initial = "0.3 Nm s/rad", d.lower = "0.05 Nm s/rad", d.upper = "1 Nm s/rad";
  d.scale = Scale::Log;
  k.where = "calib.yaml: parameters[0]", d.where = "calib.yaml: parameters[1]";
  c.parameters = {k, d};
  const Problem lin(c, models::LoadModel(model_path), ds);
  const FitResult rl = RunFit(lin);
  c.mode = EvalMode::Time;
  const Problem tim(c, models::LoadModel(model_path), ds, plan);
  EXPECT_EQ(tim.points()[0].plan_point, 0);
  const FitResult rt = RunFit(tim);
  ASSERT_TRUE(rl.converged) << rl.termination;
  ASSERT_TRUE(rt.converged) << rt.termination;
  EXPECT_NEAR(rl.value_si[0] / 1295.7, 1, 1e-4);
  EXPECT_NEAR(rl.value_si[1] / 0.18, 1, 1e-3);
  // The virtual test leaves < 1e-4 of the start-up transient and integrates at rtol 1e-7:
  // the time fit agrees with the linear one to 0.1 % in stiffness and 1 % in damping.
  EXPECT_NEAR(rt.value_si[0] / rl.value_si[0], 1, 1e-3);
  EXPECT_NEAR(rt.value_si[1] / rl.value_si[1], 1, 1e-2);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("dyno_2dof: linear K %.3f C %.5f (%ld evaluations, %.3f s); time K %.3f C %.5f (%ld evaluations, %.3f s)\n",
              rl.value_si[0], rl.value_si[1], rl.evaluations, rl.wall_s, rt.value_si[0], rt.value_si[1], rt.evaluations,
              rt.wall_s);
  EXPECT_LT(wall, 10.0);
}

}  // namespace
}  // namespace ttfit::calibration
