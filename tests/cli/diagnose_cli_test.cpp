// The CLI contract for `ttfit diagnose`: bad arguments are refused with exit 2 and one line
// before any fitting (the end-to-end run on the shipped campaign, which takes seconds, is in
// tests/scenarios/diagnosis/diagnose_cli_test.cpp).
#include "tests/cli/run_command.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <unistd.h>

namespace {

namespace fs = std::filesystem;

using ::testing::HasSubstr;
using ttfit::testing::RunCommand;

const fs::path kRoot = TTFIT_SOURCE_DIR;
const std::string kBin = TTFIT_BINARY;
const fs::path kCampaign = kRoot / "configs/campaigns/one_stage_td_locked";

fs::path Temp(const std::string& name) { return ttfit::testing::TempPath("diagnosecli", name); }

TEST(CliDiagnose, BadArgumentsAreOneLineAndExit2BeforeAnyFit) {
  const std::string calib = (kCampaign / "calibrate.yaml").string();
  const fs::path out = Temp("bad");
  fs::remove_all(out);
  const struct {
    std::string args, message;
  } cases[] = {
      {"--rounds x", "--rounds: 'x' is not 'auto' or a whole number 1..100"},
      {"--rounds 0", "--rounds: '0' is not 'auto' or a whole number 1..100"},
      {"--effects bogus", "--effects: unknown effect 'bogus' (known: added_inertia, viscous_damping"},
      {"--apply 0", "--apply"},
      {"--threshold nan", "--threshold"},
      {"--min-gain 101", "--min-gain"},
      {"--hold-absorbed", "--hold-absorbed: needs --apply (the candidate whose held variant to apply)"},
      {"--apply x", "--apply: 'x' is not a rank 1.. or EFFECT:TARGET"},

  };
  for (const auto& c : cases) {
    std::string text;
    EXPECT_EQ(RunCommand(kBin + " diagnose " + calib + " " + c.args + " --out " + out.string(), &text), 2) << c.args;
    EXPECT_THAT(text, HasSubstr(c.message)) << c.args;
    EXPECT_EQ(std::count(text.begin(), text.end(), '\n'), 1) << c.args << ": " << text;
    EXPECT_FALSE(fs::exists(out)) << c.args;
  }
  // a candidate that is not there: known once the CALIB is fitted (the stage's candidates), before
  // any candidate is
  for (const auto& c : {std::pair<std::string, std::string>{"--apply lash:nowhere", "--apply lash:nowhere: round 1 has no "
                                                                                   "candidate lash on nowhere"},
                        {"--apply 1000", "--apply 1000: round 1 has 25 candidates"}}) {
    std::string text;
    EXPECT_EQ(RunCommand(kBin + " diagnose " + calib + " " + c.first + " --quiet --out " + out.string(), &text), 2) << c.first;
    EXPECT_THAT(text, HasSubstr("ttfit diagnose: error: " + c.second + "\n")) << c.first;
    EXPECT_FALSE(fs::exists(out)) << c.first;
  }
}

}  // namespace
