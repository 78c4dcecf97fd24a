// Joint calibration across builds (CALIB `builds:`, docs/calibration_format.md "Joint calibration
// across builds"): the joint problem is its builds' problems side by side (the same residuals at
// the same values), a joint CALIB of one build fits as the plain CALIB does, the shipped CPA-study
// campaign (builds A, B, D of chapter 5) recovers the shared CPA damping table and the per-build
// straight springs, its output files read back, and bad joint setups are one-line errors.
#include "estimation/calibration/calibration.hpp"
#include "estimation/calibration/fit.hpp"
#include "estimation/data/dataset.hpp"
#include "models/model_loader.hpp"
#include "models/units.hpp"
#include "tests/shipped_calibs.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <vector>

namespace fs = std::filesystem;
using namespace ttfit;
using namespace ttfit::calibration;

namespace {

const std::string kJoint = std::string(TTFIT_SOURCE_DIR) + "/configs/campaigns/cpa_study_joint/calibrate.yaml";

CalibConfig Quiet(CalibConfig c) {
  c.solver.progress = false;
  return c;
}

// The joint problem's value of every free parameter at scaled u, by the name a build's own
// problem gives it (the model path: "straight_spring.stiffness@pinned_cpa" -> its path in build
// pinned_cpa).
std::map<std::string, double> ValuesForBuild(const Problem& joint, const std::vector<double>& u, const std::string& build) {
  std::map<std::string, double> v;
  for (int j = 0; j < joint.num_parameters(); ++j) {
    std::string name = joint.parameters()[static_cast<size_t>(j)].name;
    const size_t at = name.find('@');
    if (at != std::string::npos) {
      if (name.substr(at + 1) != build) continue;
      name = name.substr(0, at);
    }
    v[name] = joint.ToSi(j, u[static_cast<size_t>(j)]);
  }
  return v;
}

void ExpectError(const std::string& yaml, const std::string& want) {
  try {
    const CalibConfig c = ParseCalibConfig(yaml, "joint.yaml", std::string(TTFIT_SOURCE_DIR) + "/configs/campaigns/cpa_study_joint");
    const Problem p(Quiet(c), LoadBuilds(c));
    ADD_FAILURE() << "no error for:\n" << yaml;
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(want), std::string::npos) << what;
    EXPECT_EQ(what.find('\n'), std::string::npos) << "not one line: " << what;
  }
}

// A joint CALIB text over the shipped builds with `params` as its parameters (and tables).
std::string JointYaml(const std::string& params, const std::string& extra = "") {
  return "builds:\n"
         "  - {name: unmodified, model: model_unmodified.yaml, dataset: ../../../datasets/cpa_unmodified.h5}\n"
         "  - {name: pinned_damper, model: model_pinned_damper.yaml, dataset: ../../../datasets/cpa_pinned_damper.h5}\n" +
         params + extra;
}

}  // namespace

// At any parameter values, each build's block of the joint residuals is exactly what that
// build's own problem computes at the same values: joining adds nothing and loses nothing.
TEST(JointProblem, ResidualsAreEachBuildsOwnAtTheSameValues) {
  const CalibConfig c = Quiet(LoadCalibConfig(kJoint));
  const Problem joint(c, LoadBuilds(c));
  ASSERT_EQ(joint.num_builds(), 4);
  std::vector<double> u = joint.InitialScaled();
  const auto lo = joint.LowerScaled(), hi = joint.UpperScaled();
  for (size_t j = 0; j < u.size(); ++j) u[j] += 0.3 * (hi[j] - u[j]) * (j % 2 ? 1 : 0.5);  // off the start, inside
  std::vector<double> r(static_cast<size_t>(joint.num_residuals()));
  ASSERT_TRUE(joint.Residuals(u.data(), r.data()));
  int data = 0;
  for (int b = 0; b < joint.num_builds(); ++b) {
    const std::string name = c.builds[static_cast<size_t>(b)].name;
    CalibConfig bc = BuildCalibConfig(c, static_cast<size_t>(b));
    const Problem own(bc, models::LoadModel(bc.model_path), data::ReadDataset(bc.dataset_path));
    const auto values = ValuesForBuild(joint, u, name);
    std::vector<double> uo;
    for (int j = 0; j < own.num_parameters(); ++j) {
      const auto it = values.find(own.parameters()[static_cast<size_t>(j)].name);
      ASSERT_NE(it, values.end()) << name << ": " << own.parameters()[static_cast<size_t>(j)].name;
      uo.push_back(own.ToScaled(j, it->second));
    }
    std::vector<double> ro(static_cast<size_t>(own.num_residuals()));
    ASSERT_TRUE(own.Residuals(uo.data(), ro.data()));
    // the build's points, in order, with their residual blocks
    int k = 0;
    for (const auto& pt : joint.points()) {
      if (pt.build != b) continue;
      const PointData& op = own.points()[static_cast<size_t>(k++)];
      EXPECT_EQ(pt.id, name + "/" + op.id);
      ASSERT_EQ(pt.count, op.count);
      for (int i = 0; i < pt.count; ++i) {
        EXPECT_NEAR(r[static_cast<size_t>(pt.offset + i)], ro[static_cast<size_t>(op.offset + i)],
                    1e-12 * std::max(1.0, std::abs(ro[static_cast<size_t>(op.offset + i)])))
            << pt.id << " residual " << i;
      }
    }
    EXPECT_EQ(k, static_cast<int>(own.points().size()));
    data += own.num_data_residuals();
  }
  EXPECT_EQ(joint.num_data_residuals(), data);
  // the CPA's order and damping knots are one parameter each for builds A, C and D; the arc
  // spring one for A, B and C; the straight spring one per build (A, B)
  std::vector<std::string> names;
  for (const auto& fp : joint.parameters()) names.push_back(fp.name);
  EXPECT_EQ(names, (std::vector<std::string>{"cpa.order", "arc_spring.stiffness", "straight_spring.stiffness@unmodified",
                                             "cpa.damping[0]", "cpa.damping[1]", "cpa.damping[2]", "cpa.damping[3]",
                                             "straight_spring.stiffness@pinned_cpa"}));
  EXPECT_EQ(joint.parameters()[0].shared_indices.size(), 2u);     // order: A, C and D
  EXPECT_EQ(joint.parameters()[1].shared_indices.size(), 2u);     // arc spring: A, B and C
  EXPECT_EQ(joint.parameters()[2].shared_indices.size(), 0u);     // A's own straight spring
  EXPECT_TRUE(joint.BuildHolds(0, joint.parameters()[0]) && !joint.BuildHolds(1, joint.parameters()[0]) &&
              joint.BuildHolds(2, joint.parameters()[0]) && joint.BuildHolds(3, joint.parameters()[0]));
}

// A joint CALIB of one build is the plain CALIB: the same fit, value for value.
TEST(JointProblem, OneBuildFitsAsThePlainCalib) {
  const std::string dir = std::string(TTFIT_SOURCE_DIR) + "/configs/campaigns/cpa_pinned_damper";
  const CalibConfig plain = Quiet(LoadCalibConfig(dir + "/calibrate_effects.yaml"));
  const CalibConfig joint = Quiet(ParseCalibConfig(
      "builds:\n  - {name: D, model: model_effects.yaml, dataset: ../../../datasets/cpa_pinned_damper.h5, plan: plan.yaml}\n"
      "parameters:\n  - {path: cpa.order, initial: 2, lower: 1.8, upper: 2.1}\n"
      "tables:\n  - {path: cpa.damping, lower: 1e-5 Nm s/rad, upper: 0.05 Nm s/rad, scale: log}\n"
      "objective: {magnitude_db: 1, antiresonance_order: 1000, antiresonance_orders: [1.8, 2.1]}\n",
      "one_build.yaml", dir));
  const FitOutcome a = Fit(plain, models::LoadModel(plain.model_path), data::ReadDataset(plain.dataset_path));
  const FitOutcome b = Fit(joint, LoadBuilds(joint));
  ASSERT_EQ(a.result.value_si.size(), b.result.value_si.size());
  for (size_t j = 0; j < a.result.value_si.size(); ++j) {
    EXPECT_EQ(a.problem->parameters()[j].name, b.problem->parameters()[j].name);
    EXPECT_NEAR(a.result.value_si[j], b.result.value_si[j], 1e-12 * std::abs(a.result.value_si[j])) << j;
    EXPECT_NEAR(a.result.std_error_si[j], b.result.std_error_si[j], 1e-9 * std::abs(a.result.std_error_si[j])) << j;
  }
  EXPECT_DOUBLE_EQ(a.result.cost, b.result.cost);
  EXPECT_EQ(b.result.modal.front().id, "D/600rpm");
}

// With a polish too: a joint CALIB of one build runs the same linear fit and then the same
// time-domain polish from it (one_stage_td_locked's calibrate_effects.yaml: surrogate steps on
// the virtual test of its plan). The linear stages agree to round-off; the polishes to 1e-6, the
// level at which the virtual test's periodic searches, spread over two threads, differ from run
// to run (3e-10 of a TTFRF measured).
TEST(JointProblem, OneBuildPolishesAsThePlainCalib) {
  const std::string dir = std::string(TTFIT_SOURCE_DIR) + "/configs/campaigns/one_stage_td_locked";
  const std::string file = dir + "/calibrate_effects.yaml";
  std::ifstream in(file);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string single = "model: model_effects.yaml\ndataset: ../../../datasets/one_stage_td_locked.h5\nplan: plan.yaml\npoints: all\n";
  ASSERT_NE(text.find(single), std::string::npos);
  text.replace(text.find(single), single.size(),
               "builds:\n  - {name: td, model: model_effects.yaml, dataset: ../../../datasets/one_stage_td_locked.h5, "
               "plan: plan.yaml}\n");
  const CalibConfig plain = Quiet(LoadCalibConfig(file));
  const CalibConfig joint = Quiet(ParseCalibConfig(text, "one_build_polish.yaml", dir));
  ASSERT_TRUE(plain.polish.enabled && joint.polish.enabled);
  const FitCheck check = CheckFit(joint, LoadBuilds(joint));
  EXPECT_TRUE(check.polish);
  EXPECT_EQ(check.polish_parameters, CheckFit(plain, models::LoadModel(plain.model_path), data::ReadDataset(plain.dataset_path)).polish_parameters);
  const FitOutcome a = Fit(plain, models::LoadModel(plain.model_path), data::ReadDataset(plain.dataset_path));
  const FitOutcome b = Fit(joint, LoadBuilds(joint));
  ASSERT_TRUE(a.polished() && b.polished()) << b.summary.message;
  ASSERT_TRUE(b.result.converged) << b.summary.message;
  EXPECT_EQ(b.problem->config().mode, EvalMode::Time);
  ASSERT_EQ(a.linear_result->value_si.size(), b.linear_result->value_si.size());
  for (size_t j = 0; j < a.linear_result->value_si.size(); ++j) {
    EXPECT_NEAR(a.linear_result->value_si[j], b.linear_result->value_si[j], 1e-12 * std::abs(a.linear_result->value_si[j])) << j;
  }
  ASSERT_EQ(a.result.value_si.size(), b.result.value_si.size());
  for (size_t j = 0; j < a.result.value_si.size(); ++j) {
    EXPECT_EQ(a.problem->parameters()[j].name, b.problem->parameters()[j].name);
    EXPECT_NEAR(a.result.value_si[j], b.result.value_si[j], 1e-6 * std::abs(a.result.value_si[j])) << a.problem->parameters()[j].name;
  }
  EXPECT_NEAR(a.result.cost, b.result.cost, 1e-6 * a.result.cost);
}

// The shipped campaign: builds A (unmodified), B (CPA pinned, its own straight spring), C
// (straight spring pinned) and D (damper pinned) fitted together recover what the truths hide
// (configs/campaigns/cpa_unmodified, cpa_pinned_cpa, cpa_pinned_straight_spring and
// cpa_pinned_damper truth.yaml): the CPA's order 1.95 and damping table
// 0.001/0.003/0.002/0.003 Nm s/rad (the goal: 15 %), the shared arc spring 48 Nm/deg and
// the straight springs 58 (A) and 70 (B) Nm/deg. The data come from the time-domain virtual test
// with 5 Nm friction on the straight spring, which the linear fit sees through its describing
// function: 2 % for the stiffnesses holds that bias (measured 0.005-0.3 %). With A's and C's
// data beside D's, every damping knot is known at least as well as from D alone.
TEST(JointCampaign, RecoversTheSharedCpaDampingAndEachBuildsStraightSpring) {
  const CalibConfig c = Quiet(LoadCalibConfig(kJoint));
  const FitOutcome out = Fit(c, LoadBuilds(c));
  ASSERT_TRUE(out.result.converged) << out.summary.message;
  std::map<std::string, std::pair<double, double>> v;  // value, standard error (SI)
  for (size_t j = 0; j < out.result.value_si.size(); ++j) {
    v[out.problem->parameters()[j].name] = {out.result.value_si[j], out.result.std_error_si[j]};
  }
  const double deg = M_PI / 180;
  EXPECT_NEAR(v["cpa.order"].first, 1.95, 0.002);
  EXPECT_NEAR(v["arc_spring.stiffness"].first * deg / 48, 1, 0.02);
  EXPECT_NEAR(v["straight_spring.stiffness@unmodified"].first * deg / 58, 1, 0.02);
  EXPECT_NEAR(v["straight_spring.stiffness@pinned_cpa"].first * deg / 70, 1, 0.02);
  const double truth[] = {0.001, 0.003, 0.002, 0.003};
  // build D alone (its own CALIB, the same table)
  const CalibConfig d = Quiet(LoadCalibConfig(std::string(TTFIT_SOURCE_DIR) + "/configs/campaigns/cpa_pinned_damper/calibrate_effects.yaml"));
  const FitOutcome alone = Fit(d, models::LoadModel(d.model_path), data::ReadDataset(d.dataset_path));
  for (int k = 0; k < 4; ++k) {
    const std::string name = "cpa.damping[" + std::to_string(k) + "]";
    std::printf("%s: joint %.6g +- %.2g (%+.1f %%), build D alone %.6g +- %.2g (%+.1f %%)\n", name.c_str(), v[name].first,
                v[name].second, 100 * (v[name].first / truth[k] - 1), alone.result.value_si[static_cast<size_t>(k + 1)],
                alone.result.std_error_si[static_cast<size_t>(k + 1)],
                100 * (alone.result.value_si[static_cast<size_t>(k + 1)] / truth[k] - 1));
    EXPECT_NEAR(v[name].first / truth[k], 1, 0.15) << name;
    EXPECT_LE(v[name].second, alone.result.std_error_si[static_cast<size_t>(k + 1)] * 1.0001) << name;
  }
  // the correlations of all eight, shared and per build, are reported
  EXPECT_EQ(out.result.correlation.rows(), 8);
}

// A joint fit.json is a joint CALIB's initial_from (names "path@build" included): the fit
// starts at that optimum and stays there.
TEST(JointCampaign, InitialFromAJointFit) {
  const CalibConfig c = Quiet(LoadCalibConfig(kJoint));
  const FitOutcome first = Fit(c, LoadBuilds(c));
  const fs::path dir = fs::temp_directory_path() / ("ttfit_joint_initial_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  WriteFitOutputs(dir.string(), first);
  CalibConfig again = c;
  again.initial_from = (dir / "fit.json").string();
  const Problem p(again, LoadBuilds(again));
  ASSERT_EQ(p.parameters().size(), first.result.value_si.size());
  for (size_t j = 0; j < p.parameters().size(); ++j) {
    EXPECT_DOUBLE_EQ(p.parameters()[j].initial_si, first.result.value_si[j]) << p.parameters()[j].name;
  }
  fs::remove_all(dir);
}

// Every file a joint fit writes reads back: fit.json (with its builds), and each build's fitted
// model, which holds the joint values (shared ones equal in every build that has them).
TEST(JointCampaign, OutputsReadBack) {
  for (const std::string& calib : ttfit::testing::ShippedJointCalibs()) {
    SCOPED_TRACE(calib);
    CalibConfig c = Quiet(LoadCalibConfig(calib));
    c.solver.max_iterations = 3;
    // the linear stage only: a polish's files are the same writers' (a joint polish's read back in
    // CliFit.JointPolishRunsOnEveryBuildFromTheJointLinearOptimum), and the shipped polish of
    // four CPA builds takes minutes
    c.polish.enabled = false;
    const FitOutcome out = Fit(c, LoadBuilds(c));
    const fs::path dir = fs::temp_directory_path() / ("ttfit_joint_outputs_" + std::to_string(::getpid()));
    fs::remove_all(dir);
    WriteFitOutputs(dir.string(), out);
    EXPECT_FALSE(fs::exists(dir / "fitted_model.yaml"));
    std::ifstream in(dir / "fit.json");
    const auto j = nlohmann::json::parse(in);
    ASSERT_EQ(j["builds"].size(), c.builds.size());
    ASSERT_EQ(j["parameters"].size(), out.problem->parameters().size());
    for (int b = 0; b < out.problem->num_builds(); ++b) {
      const auto& jb = j["builds"][static_cast<size_t>(b)];
      EXPECT_EQ(jb["name"], c.builds[static_cast<size_t>(b)].name);
      const fs::path file = dir / jb["fitted_model"].get<std::string>();
      const models::Model back = models::LoadModel(file.string());
      const std::vector<double> want = out.problem->BuildParams(out.result.full_params_si, b);
      ASSERT_EQ(back.parameters.size(), static_cast<int>(want.size())) << file;
      for (int i = 0; i < back.parameters.size(); ++i) {
        EXPECT_NEAR(back.parameters[i], want[static_cast<size_t>(i)], 1e-12 * std::max(1e-300, std::abs(want[static_cast<size_t>(i)])))
            << file << ": " << back.parameters.info(i).path;
      }
      int held = 0;
      for (const auto& fp : out.problem->parameters()) {
        if (!out.problem->BuildHolds(b, fp)) continue;
        ++held;
        const std::string path = fp.name.substr(0, fp.name.find('@'));
        EXPECT_NEAR(back.parameters.Get(path), j["parameters"][fp.name]["si"]["value"].get<double>(),
                    1e-12 * std::abs(back.parameters.Get(path)))
            << file << ": " << fp.name;
      }
      EXPECT_EQ(static_cast<int>(jb["parameters"].size()), held);
      int points = 0;
      for (const auto& pt : out.problem->points()) points += pt.build == b;
      EXPECT_EQ(static_cast<int>(jb["points"].size()), points);
    }
    fs::remove_all(dir);
  }
}

TEST(JointCalib, BadSetupsAreOneLineErrors) {
  const std::string ok_params = "parameters:\n  - {path: cpa.order, lower: 1.8, upper: 2.1}\n";
  ExpectError("model: model_unmodified.yaml\n" + JointYaml(ok_params), "a CALIB with 'builds:' gives 'model' per build");
  ExpectError(JointYaml("parameters:\n  - {path: cpa.order, lower: 1.8, upper: 2.1, builds: [B]}\n"),
              "'B' is not a build of this CALIB");
  ExpectError(JointYaml("parameters:\n  - {path: arc_spring.stiffness, lower: 30 Nm/deg, upper: 70 Nm/deg}\n"),
              "(build 'pinned_damper')");  // pinned in D: not a parameter to free there
  ExpectError(JointYaml(ok_params, "polish: {mode: time}\n"), "a time-domain polish needs 'plan:' in every build");
  ExpectError("builds:\n  - {name: a, model: model_unmodified.yaml, dataset: ../../../datasets/cpa_unmodified.h5}\n"
              "  - {name: a, model: model_pinned_damper.yaml, dataset: ../../../datasets/cpa_pinned_damper.h5}\n" + ok_params,
              "build 'a' is listed twice");
  ExpectError("builds:\n  - {name: 'a b', model: model_unmodified.yaml, dataset: ../../../datasets/cpa_unmodified.h5}\n" + ok_params,
              "is no build name");
  ExpectError(JointYaml("parameters:\n  - {path: cpa.order, lower: 1.8, upper: 2.1, builds: [unmodified]}\n"
                        "  - {path: arc_spring.stiffness, lower: 30 Nm/deg, upper: 70 Nm/deg, builds: [unmodified]}\n"),
              "build 'pinned_damper' holds no free parameter");
  ExpectError(JointYaml(ok_params, "mode: time\n"), "mode 'time' needs 'plan:' in every build");
  {  // a polish's tracked mode outside a build's own bands is left out there, as in a single build
    const CalibConfig c = Quiet(ParseCalibConfig(
        "builds:\n"
        "  - {name: unmodified, model: model_unmodified.yaml, dataset: ../../../datasets/cpa_unmodified.h5, "
        "plan: ../cpa_unmodified/plan.yaml, bands: [5, 30]}\n"
        "  - {name: pinned_damper, model: model_pinned_damper.yaml, dataset: ../../../datasets/cpa_pinned_damper.h5, "
        "plan: ../cpa_pinned_damper/plan.yaml}\n"
        "parameters:\n  - {path: cpa.order, lower: 1.8, upper: 2.1}\n"
        "polish: {mode: time, objective: {magnitude_db: 1, track: {cpa_notch: [40, 70]}}}\n",
        "joint.yaml", std::string(TTFIT_SOURCE_DIR) + "/configs/campaigns/cpa_study_joint"));
    const Problem linear(c, LoadBuilds(c));
    FitResult at_start;
    for (const auto& fp : linear.parameters()) at_start.value_si.push_back(fp.initial_si);
    const CalibConfig pc = PolishCalibConfig(c, linear, at_start);
    ASSERT_TRUE(pc.builds[0].objective.has_value());
    EXPECT_TRUE(pc.builds[0].objective->track.empty());  // 40-70 Hz lies outside unmodified's 5-30 Hz
    EXPECT_EQ(pc.objective.track.size(), 1u);             // pinned_damper (every band) keeps it
    EXPECT_NO_THROW((void)CheckFit(c, LoadBuilds(c)));
  }
  try {  // a joint polish that would leave a build nothing free is refused before the linear fit
    const CalibConfig c = Quiet(ParseCalibConfig(
        "builds:\n"
        "  - {name: unmodified, model: model_unmodified.yaml, dataset: ../../../datasets/cpa_unmodified.h5, "
        "plan: ../cpa_unmodified/plan.yaml}\n"
        "  - {name: pinned_damper, model: model_pinned_damper.yaml, dataset: ../../../datasets/cpa_pinned_damper.h5, "
        "plan: ../cpa_pinned_damper/plan.yaml}\n"
        "parameters:\n  - {path: cpa.order, lower: 1.8, upper: 2.1}\n"
        "  - {path: arc_spring.stiffness, lower: 30 Nm/deg, upper: 70 Nm/deg, builds: [unmodified]}\n"
        "polish: {mode: time, hold: [cpa.order]}\n",
        "joint.yaml", std::string(TTFIT_SOURCE_DIR) + "/configs/campaigns/cpa_study_joint"));
    (void)CheckFit(c, LoadBuilds(c));
    ADD_FAILURE() << "a polish holding the only parameter of build pinned_damper was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("polish: hold: leaves build 'pinned_damper' nothing free to polish"), std::string::npos)
        << e.what();
  }
  // one path, two entries: only as one value per build for different builds
  ExpectError(JointYaml("parameters:\n  - {path: cpa.order, lower: 1.8, upper: 2.1, builds: [unmodified]}\n"
                        "  - {path: cpa.order, lower: 1.9, upper: 2.0, builds: [pinned_damper]}\n"),
              "path: 'cpa.order' is also listed at");
  // a shared table must be the same table in each build (here build A's has three knots)
  {
    const fs::path dir = fs::temp_directory_path() / ("ttfit_joint_bad_" + std::to_string(::getpid()));
    fs::create_directories(dir);
    const std::string src = std::string(TTFIT_SOURCE_DIR) + "/configs/campaigns/cpa_study_joint/model_unmodified.yaml";
    std::ifstream in(src);
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const std::string four = "speed: [600 rpm, 1200 rpm, 1800 rpm, 2100 rpm]", three = "speed: [600 rpm, 1200 rpm, 1800 rpm]";
    ASSERT_NE(text.find(four), std::string::npos);
    text.replace(text.find(four), four.size(), three);
    const std::string d4 = "0.002 Nm s/rad, 0.002 Nm s/rad, 0.002 Nm s/rad, 0.002 Nm s/rad";
    ASSERT_NE(text.find(d4), std::string::npos);
    text.replace(text.find(d4), d4.size(), "0.002 Nm s/rad, 0.002 Nm s/rad, 0.002 Nm s/rad");
    std::ofstream(dir / "three_knots.yaml") << text;
    ExpectError("builds:\n  - {name: A3, model: " + (dir / "three_knots.yaml").string() +
                    ", dataset: ../../../datasets/cpa_unmodified.h5}\n"
                    "  - {name: pinned_damper, model: model_pinned_damper.yaml, dataset: ../../../datasets/cpa_pinned_damper.h5}\n"
                    "tables:\n  - {path: cpa.damping, lower: 1e-5 Nm s/rad, upper: 0.05 Nm s/rad, scale: log, smoothness: 1}\n",
                "the table 'cpa.damping' has other free knots in build 'pinned_damper' than in build 'A3'");
    fs::remove_all(dir);
  }
  try {  // per_build and builds belong to joint CALIBs
    (void)ParseCalibConfig("model: m.yaml\ndataset: d.h5\nparameters:\n  - {path: a, lower: 1, upper: 2, per_build: true}\n",
                           "one.yaml", ".");
    ADD_FAILURE() << "per_build accepted without builds:";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("'per_build' is for a joint calibration"), std::string::npos) << e.what();
  }
  // the commands of one model and one dataset say so
  try {
    RequireSingleBuild(LoadCalibConfig(kJoint), "ttfit compare");
    ADD_FAILURE() << "joint CALIB accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("ttfit compare takes a CALIB of one model and one dataset"), std::string::npos)
        << e.what();
  }
}
