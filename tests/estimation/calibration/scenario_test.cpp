// Calibration scenarios: the shipped one_stage_td_locked campaign fitted with the model that
// contains its true effect classes (issue goals: fn < 1 %, zeta < 5 % at every speed, friction
// knots within 10 % of the truth); fitting never opens a truth file; time mode recovers the same
// parameters as linear mode on a small linear case (dyno_2dof, a 3-record inline plan).
// Only these tests read configs/campaigns/one_stage_td_locked/truth.yaml, to score results.
#include "estimation/calibration/calibration.hpp"
#include "tests/estimation/calibration/synthetic_helpers.hpp"
#include "estimation/data/dataset.hpp"
#include "estimation/signal/test_plan.hpp"
#include "models/assembly.hpp"
#include "models/linear.hpp"
#include "models/model_loader.hpp"
#include "models/units.hpp"

#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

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
  ASSERT_TRUE(fs::exists(cfg.dataset_path)) << "shipped dataset missing: " << cfg.dataset_path;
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
  // The 750 rpm knot's optimum is its 0 Nm bound: the active-set loop holds it there, so every
  // start converges in a few Gauss-Newton steps to the same cost (Ceres' projected steps alone
  // crawled along the bound for 60-70 iterations and stopped 1.2 % above this cost).
  for (const auto& st : r.starts) {
    EXPECT_TRUE(st.converged) << st.message;
    EXPECT_LE(st.iterations, 30);
    EXPECT_NEAR(st.cost / r.cost, 1.0, 1e-6);
  }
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
  const data::Dataset ds = testing::PerfectDataset(truth, {0}, plan.frequencies_Hz);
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
  // jacobian: linear takes the LM Jacobian from the linear model; for a linear model that is
  // the time-domain Jacobian itself, so the same optimum, at one virtual test per iteration.
  // the time fit of c as it stands, and its agreement with the finite-difference time fit
  auto time_fit = [&] {
    const Problem p(c, models::LoadModel(model_path), ds, plan);
    return RunFit(p);
  };
  auto expect_time_optimum = [&](const FitResult& r) {
    EXPECT_NEAR(r.value_si[0] / rt.value_si[0], 1, 1e-4);
    EXPECT_NEAR(r.value_si[1] / rt.value_si[1], 1, 1e-3);
  };
  c.solver.jacobian = JacobianKind::Linear;
  const FitResult rtl = time_fit();
  ASSERT_TRUE(rtl.converged) << rtl.termination;
  expect_time_optimum(rtl);
  EXPECT_GT(rtl.linear_evaluations, 0);
  EXPECT_LT(rtl.evaluations, rt.evaluations / 2) << "the time-domain evaluations are the residuals only";
  std::printf("dyno_2dof time, linear Jacobian: K %.3f C %.5f (%ld time + %ld linear evaluations, %.3f s)\n",
              rtl.value_si[0], rtl.value_si[1], rtl.evaluations, rtl.linear_evaluations, rtl.wall_s);
  // method surrogate: the linear model corrected by the virtual test's residuals is fitted in
  // full; for a linear model the correction is the integration error only, so the first step
  // lands on the optimum up to how that error changes with the parameters, a second refines it
  // by less than the 1e-5 stopping rule, and LM on the time-domain residuals confirms.
  c.solver.method = SolverMethod::Surrogate;
  const FitResult rs = time_fit();
  ASSERT_TRUE(rs.converged) << rs.termination;
  EXPECT_NE(rs.termination.find("surrogate steps, then LM: CONVERGENCE"), std::string::npos) << rs.termination;
  expect_time_optimum(rs);
  EXPECT_LE(rs.starts[0].iterations, 3) << rs.termination;
  EXPECT_LE(rs.evaluations, rtl.evaluations);
  std::printf("dyno_2dof time, surrogate: K %.3f C %.5f (%d steps, %ld time + %ld linear evaluations, %.3f s)\n",
              rs.value_si[0], rs.value_si[1], rs.starts[0].iterations, rs.evaluations, rs.linear_evaluations, rs.wall_s);
}

// ---------------------------------------------------------------- (d) time-domain polish
// The linear (describing-function) fit of one_stage_td_locked with its true effect classes is
// biased where friction dominates: at 2000 rpm (4 Nm) the first-harmonic describing function
// and the tanh friction of the virtual test differ, and the fitted 2000 rpm knot is ~2 % low. A
// time-mode polish from the linear optimum with the linear model's Jacobian (4 tones at the
// resonance per point, 9.4-10 Hz: one 13 s record per tone) must lower the time-domain cost
// and remove most of that bias, in a handful of virtual tests per point, with either time-mode
// method (lm: Levenberg-Marquardt on the virtual test's residuals; surrogate: repeated fits of
// the linear model corrected by them).
TEST(CalibrationTimeMode, PolishFromTheLinearFitRemovesTheDescribingFunctionBias) {
  CalibConfig c = LoadCalibConfig(kCampaign + "/calibrate_effects.yaml");
  ASSERT_TRUE(fs::exists(c.dataset_path)) << "shipped dataset missing: " << c.dataset_path;
  c.solver.progress = false;
  c.solver.multistart = 1;
  const data::Dataset ds = data::ReadDataset(c.dataset_path);
  const Problem lp(c, models::LoadModel(c.model_path), ds);
  const FitResult lr = RunFit(lp);
  ASSERT_TRUE(lr.converged) << lr.termination;
  const fs::path init = fs::temp_directory_path() / "ttfit_polish_test_fit.json";
  {
    nlohmann::json j;
    for (size_t k = 0; k < lp.parameters().size(); ++k) j["parameters"][lp.parameters()[k].name]["si"]["value"] = lr.value_si[k];
    std::ofstream(init) << j.dump();
  }
  CalibConfig t = c;
  t.mode = EvalMode::Time;
  t.initial_from = init.string();
  t.bands = {{9.4, 10.0}};
  t.objective = {};
  t.objective.magnitude_db = 1;
  t.solver.jacobian = JacobianKind::Linear;
  for (const SolverMethod method : {SolverMethod::Lm, SolverMethod::Surrogate}) {
    t.solver.method = method;
    const Problem tp(t, models::LoadModel(t.model_path), ds);
    // the time-domain cost at the linear optimum
    std::vector<double> u0 = tp.InitialScaled(), r0(static_cast<size_t>(tp.num_residuals()));
    ASSERT_TRUE(tp.Residuals(u0.data(), r0.data(), true));
    double cost0 = 0;
    for (double v : r0) cost0 += 0.5 * v * v;
    tp.reset_evaluations();
    const FitResult tr = RunFit(tp);
    ASSERT_TRUE(tr.converged) << ToString(method) << ": " << tr.termination;
    EXPECT_LT(tr.cost, 0.95 * cost0) << ToString(method);
    EXPECT_LE(tr.evaluations, 12 * 4) << ToString(method) << ": virtual tests (point evaluations)";
    const models::Model truth = models::LoadModel(kCampaign + "/truth.yaml");
    const double x2000 = 2000 * models::kRpmToRadPerS;
    double truth2000 = 0;
    for (int k : truth.parameters.TableKnots("damper_fric.torque")) {
      if (std::abs(*truth.parameters.info(k).table_x - x2000) < 1e-6) truth2000 = truth.parameters[k];
    }
    ASSERT_GT(truth2000, 0);
    for (size_t j = 0; j < tp.parameters().size(); ++j) {
      if (!tp.parameters()[j].table_x || std::abs(*tp.parameters()[j].table_x - x2000) > 1e-6) continue;
      const double e_lin = lr.value_si[j] / truth2000 - 1, e_time = tr.value_si[j] / truth2000 - 1;
      std::printf("2000 rpm knot: linear %.4f Nm (%+.2f %%), time polish (%s) %.4f Nm (%+.2f %%), truth %.4f Nm; "
                  "time cost %.5f -> %.5f in %ld virtual tests + %ld linear evaluations\n",
                  lr.value_si[j], 100 * e_lin, ToString(method), tr.value_si[j], 100 * e_time, truth2000, cost0, tr.cost,
                  tr.evaluations, tr.linear_evaluations);
      EXPECT_LT(std::abs(e_time), 0.5 * std::abs(e_lin)) << ToString(method);
    }
  }
  fs::remove(init);
}

}  // namespace
}  // namespace ttfit::calibration
