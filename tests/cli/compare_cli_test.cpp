// The CLI contract for `ttfit compare`: the summary, DIR/compare.json and residuals.csv of the
// shipped one_stage_td_locked baseline (its known zeta error at 2000 rpm), --model with a fit's
// fitted_model.yaml, the MODEL DATA form, and bad input refused with exit 2 and one line.
#include "tests/cli/run_command.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <string>
#include <unistd.h>

namespace {

namespace fs = std::filesystem;

using ::testing::HasSubstr;
using ttfit::testing::RunCommand;

const fs::path kRoot = TTFIT_SOURCE_DIR;
const std::string kBin = TTFIT_BINARY;
const std::string kCalib = (kRoot / "configs/campaigns/one_stage_td_locked/calibrate.yaml").string();

fs::path Temp(const std::string& name) {
  return fs::temp_directory_path() / ("ttfit_comparecli_" + std::to_string(::getpid()) + "_" + name);
}

nlohmann::json Point(const nlohmann::json& j, const std::string& id) {
  for (const auto& p : j["points"]) {
    if (p["point"] == id) return p;
  }
  return {};
}

int Lines(const std::string& s) { return static_cast<int>(std::count(s.begin(), s.end(), '\n')); }

// The baseline at its initial values (damper 15 Nm/deg, the model file's friction table and
// loss factor; the truth is 17 Nm/deg with ATF damping and more friction at speed): the model's
// mode is too low everywhere and its zeta error runs from +37.6 % at 750 rpm to -28.3 % at
// 2000 rpm (measured, Release; fn -3.6 % there). Pinned to +-1 point of % for zeta and +-0.5
// for fn: far below the differences between points (tens of %), far above anything that can
// change run to run (a deterministic linear evaluation: nothing) and loose enough for a
// different libm or compiler in the spline's last digits.
TEST(CliCompare, BaselineAtItsInitialValuesShowsTheZetaErrorAt2000rpm) {
  const fs::path out = Temp("baseline");
  fs::remove_all(out);
  std::string log;
  ASSERT_EQ(RunCommand(kBin + " compare " + kCalib + " --out " + out.string(), &log), 0) << log;
  EXPECT_THAT(log, HasSubstr("2000rpm"));
  EXPECT_THAT(log, HasSubstr("results in " + out.string() + "/ (compare.json, residuals.csv)"));
  for (const char* f : {"compare.json", "residuals.csv", "manifest.json"}) EXPECT_TRUE(fs::exists(out / f)) << f;
  std::ifstream in(out / "compare.json");
  const auto j = nlohmann::json::parse(in);
  EXPECT_EQ(j["sigma"]["n_d"].get<int>(), 3);
  const auto p = Point(j, "2000rpm");
  ASSERT_FALSE(p.is_null());
  EXPECT_NEAR(p["zeta"]["error"].get<double>(), -28.3, 1.0);
  EXPECT_NEAR(p["fn"]["error"].get<double>(), -3.6, 0.5);
  EXPECT_NEAR(Point(j, "750rpm")["zeta"]["error"].get<double>(), 37.6, 1.0);
  EXPECT_FALSE(p["zeta_pass"].get<bool>());
  std::ifstream csv(out / "residuals.csv");
  std::string header;
  std::getline(csv, header);
  EXPECT_EQ(header.rfind("point,speed_rpm,frequency_Hz,measured_db,model_db,residual_db,sigma_db,residual_sigmas,", 0), 0u);
  // a used DIR is refused, --force replaces it
  EXPECT_EQ(RunCommand(kBin + " compare " + kCalib + " --quiet --out " + out.string(), &log), 2) << log;
  EXPECT_EQ(Lines(log), 1) << log;
  EXPECT_EQ(RunCommand(kBin + " compare " + kCalib + " --quiet --force --out " + out.string(), &log), 0) << log;
  fs::remove_all(out);
}

// After `ttfit fit` the baseline still misses the ATF damping: its zeta error at 2000 rpm is
// the known ~ -10 % (docs/calibration_format.md, "Results"); compare --model fitted_model.yaml
// shows it against the CALIB's data.
TEST(CliCompare, FittedModelShowsTheKnownZetaErrorAfterTheFit) {
  const fs::path fit = Temp("fit");
  const fs::path out = Temp("fitted");
  fs::remove_all(fit);
  fs::remove_all(out);
  std::string log;
  ASSERT_EQ(RunCommand(kBin + " fit " + kCalib + " --quiet --out " + fit.string(), &log), 0) << log;
  ASSERT_EQ(RunCommand(kBin + " compare " + kCalib + " --model " + (fit / "fitted_model.yaml").string() + " --out " +
                           out.string(),
                       &log),
            0)
      << log;
  std::ifstream fj(fit / "fit.json");
  const auto fitted = nlohmann::json::parse(fj);
  std::ifstream in(out / "compare.json");
  const auto j = nlohmann::json::parse(in);
  EXPECT_THAT(j["model"].get<std::string>(), HasSubstr("fitted_model.yaml"));
  // the same zeta error as the fit reports for its optimum (same points, bands, modal metrics)
  double fit_zeta = 0;
  for (const auto& row : fitted["modal"]) {
    if (row["point"] == "2000rpm") fit_zeta = row["zeta_error_pct"].get<double>();
  }
  const auto p = Point(j, "2000rpm");
  EXPECT_NEAR(p["zeta"]["error"].get<double>(), fit_zeta, 1e-6);
  EXPECT_NEAR(p["zeta"]["error"].get<double>(), -10, 4);
  fs::remove_all(fit);
  fs::remove_all(out);
}

TEST(CliCompare, ModelAgainstADatasetWithDefaultBands) {
  std::string log;
  ASSERT_EQ(RunCommand(kBin + " compare " + (kRoot / "configs/campaigns/dyno_2dof/baseline.yaml").string() + " " +
                           (kRoot / "datasets/dyno_2dof.h5").string(),
                       &log),
            0)
      << log;
  EXPECT_THAT(log, HasSubstr("compare: baseline.yaml against dyno_2dof.h5 (no CALIB), 1 point, all tones"));
  EXPECT_THAT(log, HasSubstr("all tones"));
}

TEST(CliCompare, BadInputIsOneLineAndExit2) {
  const fs::path out = Temp("bad");
  fs::remove_all(out);
  struct Case {
    std::string args, expect;
  };
  const std::vector<Case> cases = {
      {"compare " + (kRoot / "nothere.yaml").string(), "File does not exist"},
      {"compare " + kCalib + " --model " + (kRoot / "nothere.yaml").string(), "--model: File does not exist"},
      {"compare " + kCalib + " --model " + (kRoot / "datasets/one_stage_td_locked.truth.yaml").string(),
       "fitting never reads truth files"},
      {"compare " + kCalib + " --model " + (kRoot / "configs/campaigns/one_stage_td_locked/plan.yaml").string(),
       "plan.yaml"},
      {"compare " + kCalib + " " + (kRoot / "README.md").string(), "not a dataset"},
  };
  for (const auto& c : cases) {
    std::string log;
    EXPECT_EQ(RunCommand(kBin + " " + c.args + " --out " + out.string(), &log), 2) << c.args << "\n" << log;
    EXPECT_EQ(Lines(log), 1) << log;
    EXPECT_THAT(log, HasSubstr("ttfit compare: error: ")) << log;
    EXPECT_THAT(log, HasSubstr(c.expect)) << log;
    EXPECT_FALSE(fs::exists(out)) << c.args;
  }
}

}  // namespace
