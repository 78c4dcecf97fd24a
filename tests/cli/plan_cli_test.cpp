// `ttfit plan` and explicit records: the CSV that `ttfit plan PLAN.yaml --out matrix.csv` writes,
// named by a plan with `records: matrix.csv` (same sampling, spectral and points, no
// frequencies/excitation), gives the same CSV again — for the example plan, every shipped
// campaign plan and a plan with per-point phases (kept per point).
#include "tests/cli/run_command.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;

using ttfit::testing::ReadFile;
using ttfit::testing::RunCommand;
using ttfit::testing::TempPath;

const fs::path kRoot = TTFIT_SOURCE_DIR;
const std::string kBin = TTFIT_BINARY;

// `text` without its top-level blocks `keys` (the key's line and the indented lines below it).
std::string WithoutTopLevel(const std::string& text, const std::set<std::string>& keys) {
  std::istringstream in(text);
  std::string out, line;
  bool skipping = false;
  while (std::getline(in, line)) {
    const bool top = !line.empty() && line[0] != ' ' && line[0] != '#';
    if (top) skipping = keys.count(line.substr(0, line.find(':'))) > 0;
    if (!skipping) out += line + "\n";
  }
  return out;
}

TEST(PlanCli, MatrixRoundTripThroughRecords) {
  std::vector<fs::path> plans = {kRoot / "configs/plans/example_tritone.yaml"};
  for (const auto& c : fs::directory_iterator(kRoot / "configs/campaigns")) {
    if (fs::exists(c.path() / "plan.yaml")) plans.push_back(c.path() / "plan.yaml");
  }
  ASSERT_GE(plans.size(), 8u);
  const fs::path dir = TempPath("plancli", "roundtrip");
  fs::remove_all(dir);
  fs::create_directories(dir);
  // per-point phases: a matrix whose points differ
  {
    std::string t = ReadFile(plans.front());
    const std::string from = "per_point_phases: false";
    ASSERT_NE(t.find(from), std::string::npos);
    t.replace(t.find(from), from.size(), "per_point_phases: true");
    std::ofstream(dir / "per_point.yaml") << t;
    plans.push_back(dir / "per_point.yaml");
  }
  for (const fs::path& plan : plans) {
    SCOPED_TRACE(plan.string());
    std::string text;
    ASSERT_EQ(RunCommand(kBin + " plan " + plan.string() + " --out " + (dir / "matrix.csv").string(), &text), 0) << text;
    const std::string matrix = ReadFile(dir / "matrix.csv");
    ASSERT_FALSE(matrix.empty());
    std::ofstream(dir / "replay.yaml") << WithoutTopLevel(ReadFile(plan), {"frequencies", "excitation"})
                                       << "records: matrix.csv\n";
    ASSERT_EQ(RunCommand(kBin + " plan " + (dir / "replay.yaml").string(), &text), 0) << text;
    EXPECT_EQ(text, matrix);
  }
  // the per-point replay reports its records per point
  std::string text;
  ASSERT_EQ(RunCommand(kBin + " plan " + (dir / "replay.yaml").string() + " --out " + (dir / "again.csv").string(), &text),
            0);
  EXPECT_EQ(text, "ttfit plan: 6 points, 204 records in all, per point (102 frequencies, at most 3 tones per record) -> " +
                      (dir / "again.csv").string() + "\n");
  fs::remove_all(dir);
}

}  // namespace
