// The CLI contract for `ttfit tune`: the output folder and its files, --check, exit codes and
// one-line errors, nothing written for bad input.
#include "tests/cli/run_command.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <string>

namespace {

using ttfit::testing::ReadFile;
using ttfit::testing::RunCommand;
using ttfit::testing::TempPath;

const std::string kTune = std::string(TTFIT_SOURCE_DIR) + "/configs/tune/";

int Tune(const std::string& args, std::string* out) { return RunCommand(std::string(TTFIT_BINARY) + " tune " + args, out); }

TEST(CliTune, WritesTheFolderAndItsSummary) {
  const auto dir = TempPath("tune", "tva");
  std::filesystem::remove_all(dir);
  std::string out;
  ASSERT_EQ(Tune(kTune + "tva_den_hartog.yaml --out " + dir.string() + " --quiet", &out), 0) << out;
  EXPECT_NE(out.find("peak objective (band 5-30 Hz): 20.006 dB -> 16.134 dB"), std::string::npos) << out;
  EXPECT_EQ(out.find("tune: start"), std::string::npos) << "--quiet prints no progress: " << out;
  for (const char* f : {"tune.json", "tuned_values.csv", "points.csv", "robustness.csv", "ttfrf.csv", "tuned_model.yaml", "manifest.json"}) {
    EXPECT_TRUE(std::filesystem::is_regular_file(dir / f)) << f;
  }
  EXPECT_FALSE(std::filesystem::exists(dir / "confirm.csv"));
  const auto j = nlohmann::json::parse(ReadFile(dir / "tune.json"));
  EXPECT_EQ(j["format"], "ttfit-tune");
  EXPECT_NEAR(j["parameters"][0]["tuned"].get<double>(), 453.506, 1e-3);
  EXPECT_EQ(nlohmann::json::parse(ReadFile(dir / "manifest.json"))["command"], "tune");
  // a second run into the used folder is refused; --force replaces it
  EXPECT_EQ(Tune(kTune + "tva_den_hartog.yaml --out " + dir.string() + " --quiet", &out), 2) << out;
  EXPECT_NE(out.find("ttfit tune: error:"), std::string::npos) << out;
  EXPECT_EQ(Tune(kTune + "tva_den_hartog.yaml --out " + dir.string() + " --quiet --force", &out), 0) << out;
  // the tuned model is a model ttfit reads: its FRF runs
  EXPECT_EQ(RunCommand(std::string(TTFIT_BINARY) + " modes " + (dir / "tuned_model.yaml").string(), &out), 0) << out;
  std::filesystem::remove_all(dir);
}

TEST(CliTune, CheckAndBadInput) {
  std::string out;
  EXPECT_EQ(Tune(kTune + "damper_isolation.yaml --check", &out), 0) << out;
  EXPECT_NE(out.find("valid: 3 design parameters, 4 points, 1 constraint"), std::string::npos) << out;
  const auto bad = TempPath("tune", "bad.yaml");
  std::ofstream(bad) << "model: " << kTune << "../models/tva_sdof.yaml\n"
                     << "parameters:\n  - {path: absorber.stiffness, lower: 200 Nm/rad, upper: 800 Nm/rad}\n"
                     << "objective: {kind: peak, band: [30 Hz, 5 Hz]}\n";
  const auto dir = TempPath("tune", "bad_out");
  std::filesystem::remove_all(dir);
  EXPECT_EQ(Tune(bad.string() + " --out " + dir.string(), &out), 2);
  EXPECT_EQ(out, "ttfit tune: error: " + bad.string() +
                     ":4: objective.band: empty band: lower edge 30 Hz is not below the upper edge 5 Hz\n");
  EXPECT_FALSE(std::filesystem::exists(dir));
  std::filesystem::remove(bad);
}

// --force never takes an input with it: an output folder that holds the confirmation plan is
// refused, and the plan stays.
TEST(CliTune, OutputFolderHoldingTheConfirmationPlanIsRefused) {
  const auto root = TempPath("tune", "inputs");
  std::filesystem::remove_all(root);
  std::filesystem::create_directories(root / "plans");
  std::filesystem::copy_file(kTune + "plans/ptva_sun.yaml", root / "plans/ptva_sun.yaml");
  std::string text = ReadFile(kTune + "ptva_sun.yaml");
  text.replace(text.find("../models/ptva_sun.yaml"), 23, kTune + "../models/ptva_sun.yaml");
  std::ofstream(root / "tune.yaml") << text;
  std::string out;
  EXPECT_EQ(Tune((root / "tune.yaml").string() + " --out " + (root / "plans").string() + " --force --quiet", &out), 2) << out;
  EXPECT_NE(out.find("ttfit tune: error: --out"), std::string::npos) << out;
  EXPECT_TRUE(std::filesystem::is_regular_file(root / "plans/ptva_sun.yaml"));
  std::filesystem::remove_all(root);
}

// Ctrl-C during the search: exit 130, one line saying so, nothing written.
TEST(CliTune, InterruptWritesNothing) {
  const auto dir = TempPath("tune", "interrupted");
  std::filesystem::remove_all(dir);
  std::string out;
  // --foreground: only ttfit gets the SIGINT. Without it timeout signals ttfit and then its whole
  // process group, and a second SIGINT after the first was handled ends the process at once (as
  // a second Ctrl-C should), which made this test fail now and then on a loaded machine.
  const int code = RunCommand("timeout --foreground --preserve-status -s INT 2 " + std::string(TTFIT_BINARY) + " tune " + kTune +
                                  "damper_isolation.yaml --quiet --out " + dir.string(),
                              &out);
  EXPECT_EQ(code, 130) << out;
  EXPECT_NE(out.find("ttfit tune: interrupted by SIGINT; nothing written"), std::string::npos) << out;
  EXPECT_FALSE(std::filesystem::exists(dir));
}

}  // namespace
