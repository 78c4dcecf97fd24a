// `ttfit synth` regenerates the shipped datasets bit for bit from their truth model, plan and
// seed (scripts/make-datasets), including the raw time records of dyno_2dof; and the truth
// sidecar beside each is reproduced exactly.
#include "tests/cli/run_command.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace {

namespace fs = std::filesystem;

std::string Slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

using ttfit::testing::RunCommand;

void ExpectRegenerates(const std::string& campaign, const std::string& extra) {
  const fs::path root = TTFIT_SOURCE_DIR;
  const fs::path dir = fs::temp_directory_path() / ("ttfit_regen_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const fs::path out = dir / (campaign + ".h5");
  std::string log;
  const int rc = RunCommand("cd " + root.string() + " && " + TTFIT_BINARY + " synth configs/campaigns/" + campaign +
                        "/truth.yaml --plan configs/campaigns/" + campaign + "/plan.yaml --out " + out.string() +
                        " --seed 1 " + extra,
                    &log);
  ASSERT_EQ(rc, 0) << log;
  EXPECT_TRUE(Slurp(out) == Slurp(root / "datasets" / (campaign + ".h5"))) << campaign << ".h5 differs from the shipped file";
  EXPECT_EQ(Slurp(dir / (campaign + ".truth.yaml")), Slurp(root / "datasets" / (campaign + ".truth.yaml")));
  fs::remove_all(dir);
}

TEST(SynthRegenerates, Dyno2DofWithRawRecords) { ExpectRegenerates("dyno_2dof", "--raw"); }
TEST(SynthRegenerates, OneStageTdLocked) { ExpectRegenerates("one_stage_td_locked", ""); }
TEST(SynthRegenerates, TritoneTdLocked) { ExpectRegenerates("tritone_td_locked", ""); }

TEST(SynthRegenerates, DifferentSeedGivesDifferentNoise) {
  const fs::path root = TTFIT_SOURCE_DIR;
  const fs::path dir = fs::temp_directory_path() / ("ttfit_seed_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const fs::path out = dir / "dyno_2dof.h5";
  ASSERT_EQ(RunCommand("cd " + root.string() + " && " + TTFIT_BINARY +
               " synth configs/campaigns/dyno_2dof/truth.yaml --plan configs/campaigns/dyno_2dof/plan.yaml --out " +
               out.string() + " --seed 2 --raw"),
            0);
  EXPECT_FALSE(Slurp(out) == Slurp(root / "datasets/dyno_2dof.h5"));
  fs::remove_all(dir);
}

}  // namespace
