// `ttfit fit` of two_stage_td_locked writes a fitted_model.yaml that `ttfit modes` loads (it used
// to exit 2: "elements.stage2.stiffness.0: unknown key '0'", the stage-2 stiffness list had been
// re-emitted as a map and its fitted value lost), with the fitted stage-2 stiffness in it and the
// model file's comments kept.
#include "tests/cli/run_command.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <unistd.h>

namespace {

namespace fs = std::filesystem;

using ttfit::testing::RunCommand;

std::string ReadText(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

TEST(CliFittedModel, TwoStageTdLockedFittedModelLoadsWithTheStage2Stiffness) {
  const fs::path dir = fs::path(TTFIT_SOURCE_DIR) / "configs/campaigns/two_stage_td_locked";
  ASSERT_TRUE(fs::exists(fs::path(TTFIT_SOURCE_DIR) / "datasets/two_stage_td_locked.h5")) << "shipped dataset missing";
  const fs::path tmp = fs::temp_directory_path() / ("ttfit_fitted_cli_" + std::to_string(::getpid()));
  fs::remove_all(tmp);
  fs::create_directories(tmp);
  // the shipped CALIB with one start (the shipped one runs three), paths made absolute
  std::string calib = ReadText(dir / "calibrate.yaml");
  calib = std::regex_replace(calib, std::regex("\nmodel: baseline.yaml"), "\nmodel: " + (dir / "baseline.yaml").string());
  calib = std::regex_replace(calib, std::regex("\ndataset: \\.\\./\\.\\./\\.\\./"), "\ndataset: " + std::string(TTFIT_SOURCE_DIR) + "/");
  calib = std::regex_replace(calib, std::regex("\nplan: plan.yaml"), "\nplan: " + (dir / "plan.yaml").string());
  calib = std::regex_replace(calib, std::regex("\nsolver: \\{multistart: 3,"), "\nsolver: {multistart: 1,");
  ASSERT_NE(calib.find("multistart: 1,"), std::string::npos);
  std::ofstream(tmp / "calibrate.yaml") << calib;
  const fs::path out = tmp / "out";
  std::string log;
  ASSERT_EQ(RunCommand(std::string(TTFIT_BINARY) + " fit " + (tmp / "calibrate.yaml").string() + " --out " + out.string() + " --quiet",
                       &log),
            0)
      << log;
  EXPECT_EQ(RunCommand(std::string(TTFIT_BINARY) + " modes " + (out / "fitted_model.yaml").string(), &log), 0) << log;
  std::ifstream js(out / "fit.json");
  const auto j = nlohmann::json::parse(js);
  const double k2 = j["parameters"]["stage2.stiffness[0]"]["value"].get<double>();
  EXPECT_EQ(j["parameters"]["stage2.stiffness[0]"]["unit"].get<std::string>(), "Nm/deg");
  EXPECT_GT(std::abs(k2 - 28), 0.5);  // the fit moved it off the nominal 28 Nm/deg
  const std::string fitted = ReadText(out / "fitted_model.yaml");
  std::smatch m;
  ASSERT_TRUE(std::regex_search(fitted, m, std::regex("stage2: +\\{type: staged_spring, between: \\[plate, hub\\], stiffness: \\[([0-9.e+-]+) Nm/deg\\],")))
      << fitted;
  EXPECT_NEAR(std::stod(m[1].str()) / k2, 1, 1e-12);
  // every line of the model file is still there but the ones holding fitted values
  const std::string original = ReadText(dir / "baseline.yaml");
  EXPECT_NE(fitted.find("# Stage 2 bottoms out at 8 deg (the knee of Figure 3.4). Rig as in one_stage_td_locked.\n"), std::string::npos);
  EXPECT_NE(fitted.find("   # eq. 3.3: 0.02 * 28 Nm/deg / 439.6 rad/s\n"), std::string::npos);
  EXPECT_EQ(std::count(fitted.begin(), fitted.end(), '\n'), std::count(original.begin(), original.end(), '\n') + 1);
  fs::remove_all(tmp);
}

}  // namespace
