// The CLI contract for `ttfit fit`: the result files of architecture.md, a fitted model that
// loads again, and bad input refused with exit 2 before anything is written.
#include "models/model_loader.hpp"
#include "tests/cli/run_command.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <array>
#include <utility>
#include <vector>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

namespace {

namespace fs = std::filesystem;

using ttfit::testing::RunCommand;

fs::path Temp(const std::string& name) {
  return fs::temp_directory_path() / ("ttfit_fitcli_" + std::to_string(::getpid()) + "_" + name);
}

TEST(CliFit, WritesTheResultFilesAndAReloadableModel) {
  const fs::path root = TTFIT_SOURCE_DIR;
  const fs::path out = Temp("dyno");
  std::string log;
  ASSERT_EQ(RunCommand(std::string(TTFIT_BINARY) + " fit " + (root / "configs/campaigns/dyno_2dof/calibrate.yaml").string() +
                   " --out " + out.string() + " --quiet",
               &log),
            0)
      << log;
  for (const char* f : {"fit.json", "parameters.csv", "modal_errors.csv", "fitted_model.yaml"}) {
    EXPECT_TRUE(fs::exists(out / f)) << f;
  }
  std::ifstream in(out / "fit.json");
  const auto j = nlohmann::json::parse(in);
  for (const char* k : {"parameters", "modal", "rms_error_db", "cost", "converged", "aic", "bic"}) {
    EXPECT_TRUE(j.contains(k)) << k;
  }
  EXPECT_TRUE(j["converged"].get<bool>());
  const auto& k12 = j["parameters"]["shaft.stiffness"];
  for (const char* k : {"value", "unit", "std_error", "lower", "upper"}) EXPECT_TRUE(k12.contains(k)) << k;
  // The test-side and model natural frequencies agree at the optimum (the shaft mode ~22 Hz).
  const auto& m0 = j["modal"][0];
  EXPECT_NEAR(m0["fn_test_Hz"].get<double>(), 22.0, 0.5);
  EXPECT_LT(std::abs(m0["fn_error_pct"].get<double>()), 0.1);
  // The fitted model is a model file again.
  EXPECT_EQ(RunCommand(std::string(TTFIT_BINARY) + " modes " + (out / "fitted_model.yaml").string(), &log), 0) << log;
  fs::remove_all(out);
}

// polish: a time-domain polish after the linear fit, in the same command. dyno_2dof is linear,
// so the virtual test of its plan reproduces the linear model and the polish stays at the
// linear optimum; fit.json is the polish's, with the linear fit under linear_fit.
TEST(CliFit, PolishRunsTheTimeDomainFitFromTheLinearOptimum) {
  const fs::path root = TTFIT_SOURCE_DIR;
  const fs::path dir = root / "configs/campaigns/dyno_2dof";
  const fs::path calib = Temp("polish.yaml");
  std::ofstream(calib) << "model: " << (dir / "baseline.yaml").string() << "\n"
                       << "dataset: " << (root / "datasets/dyno_2dof.h5").string() << "\n"
                       << "plan: " << (dir / "plan.yaml").string() << "\n"
                       << "bands: [2, 50]\n"
                       << "parameters:\n"
                       << "  - {path: shaft.stiffness, lower: 600 Nm/rad, upper: 2500 Nm/rad}\n"
                       << "  - {path: shaft.damping, lower: 0.01 Nm s/rad, upper: 2 Nm s/rad, scale: log}\n"
                       << "polish: {mode: time, bands: [18, 26], jacobian: linear, max_iterations: 5}\n";
  const fs::path out = Temp("polish");
  std::string log;
  ASSERT_EQ(RunCommand(std::string(TTFIT_BINARY) + " fit " + calib.string() + " --out " + out.string() + " --quiet", &log), 0)
      << log;
  EXPECT_NE(log.find("time-domain polish from the linear fit"), std::string::npos) << log;
  for (const char* f : {"fit.json", "parameters.csv", "modal_errors.csv", "fitted_model.yaml"}) {
    EXPECT_TRUE(fs::exists(out / "linear_fit" / f)) << "linear_fit/" << f;
  }
  std::ifstream in(out / "fit.json");
  const auto j = nlohmann::json::parse(in);
  EXPECT_EQ(j["mode"], "time");
  EXPECT_EQ(j["polish"], "time");
  EXPECT_EQ(j["jacobian_model"], "linear");
  ASSERT_TRUE(j.contains("linear_fit"));
  EXPECT_EQ(j["linear_fit"]["mode"], "linear");
  const double k_lin = j["linear_fit"]["parameters"]["shaft.stiffness"]["value"].get<double>();
  // the polish starts at the linear optimum ...
  EXPECT_DOUBLE_EQ(j["parameters"]["shaft.stiffness"]["initial"].get<double>(), k_lin);
  // ... and, the model being linear, ends there (virtual test: < 1e-4 transient, rtol 1e-7)
  EXPECT_NEAR(j["parameters"]["shaft.stiffness"]["value"].get<double>() / k_lin, 1.0, 1e-3);
  EXPECT_TRUE(j["converged"].get<bool>());
  EXPECT_GT(j["linear_model_evaluations"].get<long>(), 0);
  // Where the time went: the virtual tests' stages are parts of the virtual tests' time, and
  // every point evaluation's records are counted (the plan records that play a tone of the
  // polish's 18-26 Hz band, the same at every evaluation).
  const auto& t = j["evaluation_times_s"];
  const double vt = t["model"].get<double>();
  EXPECT_GT(vt, 0);
  EXPECT_GT(t["linear_model"].get<double>(), 0);
  double stages = 0;
  for (const char* k : {"virtual_test_setup", "periodic_search", "records_from_orbits", "settle_path", "processing"}) {
    EXPECT_GE(t[k].get<double>(), 0) << k;
    stages += t[k].get<double>();
  }
  EXPECT_LE(stages, vt);
  const auto& n = j["virtual_test_counts"];
  const long records = n["periodic_records"].get<long>() + n["settled_records"].get<long>();
  EXPECT_GT(n["periodic_records"].get<long>(), 0);
  EXPECT_GE(n["periods"].get<long>(), n["periodic_records"].get<long>());  // at least one period per search
  EXPECT_EQ(records % j["model_evaluations"].get<long>(), 0) << "the same records in every point evaluation";
  const auto& lt = j["linear_fit"]["evaluation_times_s"];
  EXPECT_GT(lt["model"].get<double>(), 0);
  EXPECT_FALSE(lt.contains("periodic_search"));  // a linear fit has no virtual-test stages
  fs::remove_all(out);
  fs::remove(calib);
}

// A joint CALIB with a polish: two builds of the same hardware and data (dyno_2dof), the shaft's
// stiffness shared and its damping one value per build. Both stages run on the joint problem;
// the linear stage is published under linear_fit/ (with each build's fitted model) before the
// polish starts, and every build's value is the one the plain polished fit finds (the model
// being linear, the polish ends at the linear optimum within the virtual test's 1e-3).
TEST(CliFit, JointPolishRunsOnEveryBuildFromTheJointLinearOptimum) {
  const fs::path root = TTFIT_SOURCE_DIR;
  const fs::path dir = root / "configs/campaigns/dyno_2dof";
  const fs::path calib = Temp("joint_polish.yaml");
  auto build = [&](const std::string& name) {
    return "  - {name: " + name + ", model: " + (dir / "baseline.yaml").string() + ", dataset: " +
           (root / "datasets/dyno_2dof.h5").string() + ", plan: " + (dir / "plan.yaml").string() + "}\n";
  };
  std::ofstream(calib) << "builds:\n" << build("first") << build("second")
                       << "bands: [2, 50]\n"
                       << "parameters:\n"
                       << "  - {path: shaft.stiffness, lower: 600 Nm/rad, upper: 2500 Nm/rad}\n"
                       << "  - {path: shaft.damping, lower: 0.01 Nm s/rad, upper: 2 Nm s/rad, scale: log, per_build: true}\n"
                       << "polish: {mode: time, bands: [18, 26], jacobian: linear, max_iterations: 5}\n";
  const std::string bin = TTFIT_BINARY;
  std::string log;
  ASSERT_EQ(RunCommand(bin + " fit " + calib.string() + " --check", &log), 0) << log;
  EXPECT_NE(log.find("valid: joint calibration of 2 builds, 3 free parameters, 2 points, "), std::string::npos) << log;
  EXPECT_NE(log.find("; a time-domain polish of 3 parameters follows"), std::string::npos) << log;
  const fs::path out = Temp("joint_polish");
  ASSERT_EQ(RunCommand(bin + " fit " + calib.string() + " --out " + out.string() + " --quiet", &log), 0) << log;
  EXPECT_NE(log.find("time-domain polish from the linear fit"), std::string::npos) << log;
  EXPECT_NE(log.find("fit.json with the linear fit under linear_fit"), std::string::npos) << log;
  for (const char* b : {"first", "second"}) {
    EXPECT_TRUE(fs::exists(out / "linear_fit/builds" / b / "fitted_model.yaml")) << b;
    for (const char* f : {"fitted_model.yaml", "compare.json", "residuals.csv"}) EXPECT_TRUE(fs::exists(out / "builds" / b / f)) << b << f;
    std::ifstream in(out / "builds" / b / "compare.json");
    EXPECT_EQ(nlohmann::json::parse(in)["mode"], "time") << b;  // the polished models, compared as they were fitted
  }
  std::ifstream in(out / "fit.json");
  const auto j = nlohmann::json::parse(in);
  EXPECT_EQ(j["mode"], "time");
  EXPECT_EQ(j["polish"], "time");
  ASSERT_TRUE(j.contains("linear_fit"));
  EXPECT_EQ(j["linear_fit"]["mode"], "linear");
  EXPECT_TRUE(j["converged"].get<bool>());
  const auto& p = j["parameters"];
  EXPECT_DOUBLE_EQ(p["shaft.stiffness"]["initial"].get<double>(), j["linear_fit"]["parameters"]["shaft.stiffness"]["value"].get<double>());
  // the plain polished fit of the same CALIB without builds
  const fs::path plain = Temp("joint_polish_plain.yaml"), plain_out = Temp("joint_polish_plain");
  std::ofstream(plain) << "model: " << (dir / "baseline.yaml").string() << "\ndataset: " << (root / "datasets/dyno_2dof.h5").string()
                       << "\nplan: " << (dir / "plan.yaml").string() << "\nbands: [2, 50]\nparameters:\n"
                       << "  - {path: shaft.stiffness, lower: 600 Nm/rad, upper: 2500 Nm/rad}\n"
                       << "  - {path: shaft.damping, lower: 0.01 Nm s/rad, upper: 2 Nm s/rad, scale: log}\n"
                       << "polish: {mode: time, bands: [18, 26], jacobian: linear, max_iterations: 5}\n";
  ASSERT_EQ(RunCommand(bin + " fit " + plain.string() + " --out " + plain_out.string() + " --quiet", &log), 0) << log;
  std::ifstream pin(plain_out / "fit.json");
  const auto pj = nlohmann::json::parse(pin);
  const double k = pj["parameters"]["shaft.stiffness"]["value"].get<double>(), c = pj["parameters"]["shaft.damping"]["value"].get<double>();
  EXPECT_NEAR(p["shaft.stiffness"]["value"].get<double>() / k, 1, 1e-3);
  EXPECT_NEAR(p["shaft.damping@first"]["value"].get<double>() / c, 1, 1e-3);
  EXPECT_NEAR(p["shaft.damping@second"]["value"].get<double>() / c, 1, 1e-3);
  // each build's fitted model file holds its polished values (fit.json's, in SI)
  for (const char* b : {"first", "second"}) {
    const ttfit::models::Model m = ttfit::models::LoadModel((out / "builds" / b / "fitted_model.yaml").string());
    EXPECT_NEAR(m.parameters.Get("shaft.stiffness") / p["shaft.stiffness"]["si"]["value"].get<double>(), 1, 1e-9) << b;
    EXPECT_NEAR(m.parameters.Get("shaft.damping") / p[std::string("shaft.damping@") + b]["si"]["value"].get<double>(), 1, 1e-9) << b;
  }
  for (const auto& f : {out, plain_out}) fs::remove_all(f);
  for (const auto& f : {calib, plain}) fs::remove(f);
}

TEST(CliFit, BadSetupIsExitTwoAndWritesNothing) {
  const fs::path root = TTFIT_SOURCE_DIR;
  const fs::path calib = Temp("bad.yaml");
  std::ofstream(calib) << "model: " << (root / "configs/campaigns/dyno_2dof/baseline.yaml").string() << "\n"
                       << "dataset: " << (root / "datasets/dyno_2dof.h5").string() << "\n"
                       << "parameters:\n  - {path: shaft.stifness, lower: 500 Nm/rad, upper: 3000 Nm/rad}\n";
  const fs::path out = Temp("never");
  std::string log;
  EXPECT_EQ(RunCommand(std::string(TTFIT_BINARY) + " fit " + calib.string() + " --out " + out.string(), &log), 2) << log;
  EXPECT_NE(log.find("shaft.stifness"), std::string::npos) << log;
  EXPECT_FALSE(fs::exists(out));
  // a polish needs the dataset's plan
  std::ofstream(calib) << "model: " << (root / "configs/campaigns/dyno_2dof/baseline.yaml").string() << "\n"
                       << "dataset: " << (root / "datasets/dyno_2dof.h5").string() << "\n"
                       << "parameters:\n  - {path: shaft.stiffness, lower: 500 Nm/rad, upper: 3000 Nm/rad}\n"
                       << "polish: {mode: time}\n";
  EXPECT_EQ(RunCommand(std::string(TTFIT_BINARY) + " fit " + calib.string() + " --out " + out.string(), &log), 2) << log;
  EXPECT_NE(log.find("polish: a time-domain polish needs 'plan:'"), std::string::npos) << log;
  EXPECT_FALSE(fs::exists(out));
  fs::remove(calib);
}

// --check applies every rule of both stages and solves nothing: the sizes of the problems on
// stdout, exit 0, no output folder; the same bad CALIB as above is exit 2 with its message.
TEST(CliFit, CheckValidatesWithoutSolvingOrWriting) {
  const fs::path root = TTFIT_SOURCE_DIR;
  const fs::path out = Temp("check_never");
  std::string log;
  const std::string calib = (root / "configs/campaigns/one_stage_td_locked/calibrate_effects.yaml").string();
  ASSERT_EQ(RunCommand(std::string(TTFIT_BINARY) + " fit " + calib + " --check --out " + out.string(), &log), 0) << log;
  EXPECT_EQ(log, calib + ": valid: 6 free parameters, 4 points, 153 residuals; a time-domain polish of 6 parameters follows\n");
  EXPECT_FALSE(fs::exists(out));
  const fs::path bad = Temp("check_bad.yaml");
  std::ofstream(bad) << "model: " << (root / "configs/campaigns/dyno_2dof/baseline.yaml").string() << "\n"
                     << "dataset: " << (root / "datasets/dyno_2dof.h5").string() << "\n"
                     << "parameters:\n  - {path: shaft.stiffness, lower: 500 Nm/rad, upper: 3000 Nm/rad}\n"
                     << "polish: {mode: time}\n";
  EXPECT_EQ(RunCommand(std::string(TTFIT_BINARY) + " fit " + bad.string() + " --check", &log), 2) << log;
  EXPECT_NE(log.find("polish: a time-domain polish needs 'plan:'"), std::string::npos) << log;
  fs::remove(bad);
}

// A joint calibration across builds (configs/campaigns/cpa_study_joint): --check gives its size,
// the fit writes the joint files and builds/NAME/ with each build's fitted model (loadable),
// compare.json and residuals.csv; `ttfit report` draws every build's points; `ttfit compare`
// compares every build at the start values (builds/NAME/), its report too; --model and
// `diagnose` refuse the joint CALIB with one line, exit 2, nothing written.
TEST(CliFit, JointCalibrationAcrossBuilds) {
  const fs::path root = TTFIT_SOURCE_DIR;
  const std::string calib = (root / "configs/campaigns/cpa_study_joint/calibrate.yaml").string();
  const std::string bin = TTFIT_BINARY;
  const fs::path out = Temp("joint");
  std::string log;
  ASSERT_EQ(RunCommand(bin + " fit " + calib + " --check", &log), 0) << log;
  EXPECT_EQ(log, calib + ": valid: joint calibration of 4 builds, 8 free parameters, 14 points, 649 residuals\n");
  ASSERT_EQ(RunCommand(bin + " fit " + calib + " --quiet --out " + out.string(), &log), 0) << log;
  EXPECT_NE(log.find("straight_spring.stiffness@pinned_cpa"), std::string::npos) << log;
  for (const char* f : {"fit.json", "fit.mat", "parameters.csv", "modal_errors.csv", "manifest.json"}) EXPECT_TRUE(fs::exists(out / f)) << f;
  EXPECT_FALSE(fs::exists(out / "fitted_model.yaml"));
  for (const char* b : {"unmodified", "pinned_cpa", "pinned_straight_spring", "pinned_damper"}) {
    for (const char* f : {"fitted_model.yaml", "compare.json", "residuals.csv"}) {
      EXPECT_TRUE(fs::exists(out / "builds" / b / f)) << b << "/" << f;
    }
    EXPECT_EQ(RunCommand(bin + " modes " + (out / "builds" / b / "fitted_model.yaml").string() + " --speed 1200", &log), 0) << b << log;
    // each build's compare.json is what `ttfit compare` of that build gives
    std::ifstream in(out / "builds" / b / "compare.json");
    const auto c = nlohmann::json::parse(in);
    EXPECT_EQ(c["format"], "ttfit-compare");
    EXPECT_GT(c["points"].size(), 0u);
  }
  const fs::path html = Temp("joint_report.html");
  ASSERT_EQ(RunCommand(bin + " report " + out.string() + " --out " + html.string(), &log), 0) << log;
  const std::string page = ttfit::testing::ReadFile(html);
  EXPECT_NE(page.find("joint calibration of 4 builds (unmodified, pinned_cpa, pinned_straight_spring, pinned_damper)"), std::string::npos);
  EXPECT_NE(page.find("pinned_cpa/2100rpm"), std::string::npos);
  EXPECT_NE(page.find("pinned_damper/600rpm"), std::string::npos);
  // compare: every build at the start, in builds/NAME/; the fitted model's compare.json has a
  // smaller rms than the start's in every build
  const fs::path cmp = Temp("joint_compare");
  ASSERT_EQ(RunCommand(bin + " compare " + calib + " --out " + cmp.string(), &log), 0) << log;
  for (const char* b : {"unmodified", "pinned_cpa", "pinned_straight_spring", "pinned_damper"}) {
    EXPECT_NE(log.find(std::string("build ") + b + ":\n"), std::string::npos) << log;
    std::ifstream s(cmp / "builds" / b / "compare.json"), f(out / "builds" / b / "compare.json");
    const auto start = nlohmann::json::parse(s), fitted = nlohmann::json::parse(f);
    EXPECT_EQ(start["points"].size(), fitted["points"].size()) << b;
    EXPECT_LT(fitted["rms_db"].get<double>(), start["rms_db"].get<double>()) << b;
  }
  ASSERT_EQ(RunCommand(bin + " report " + cmp.string() + " --out " + html.string(), &log), 0) << log;
  EXPECT_NE(ttfit::testing::ReadFile(html).find("pinned_straight_spring/600rpm"), std::string::npos);
  // one model per build: --model; diagnose takes one model and one dataset
  const fs::path never = Temp("joint_never");
  const std::string model = (out / "builds/pinned_cpa/fitted_model.yaml").string();
  for (const auto& [cmd, why] : std::vector<std::pair<std::string, std::string>>{
           {bin + " compare " + calib + " --model " + model + " --out " + never.string(), "--model: a joint calibration has one model per build"},
           {bin + " diagnose " + calib + " --out " + never.string(), "takes a CALIB of one model and one dataset"}}) {
    EXPECT_EQ(RunCommand(cmd, &log), 2) << cmd << "\n" << log;
    EXPECT_NE(log.find(why), std::string::npos) << log;
    EXPECT_EQ(std::count(log.begin(), log.end(), '\n'), 1) << log;
    EXPECT_FALSE(fs::exists(never));
  }
  fs::remove_all(cmp);
  fs::remove_all(out);
  fs::remove(html);
  fs::remove_all(Temp("joint_report_figures"));
}

}  // namespace
