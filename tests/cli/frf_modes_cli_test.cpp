// The CLI contract for `ttfit frf` and `ttfit modes`: outputs, exit codes, one-line errors,
// no partial files.
#include "tests/cli/run_command.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace {

struct CmdResult {
  int code;
  std::string out;
};

CmdResult Exec(const std::string& args) {
  CmdResult r;
  r.code = ttfit::testing::RunCommand(std::string(TTFIT_BINARY) + " " + args, &r.out);
  return r;
}

const std::string kModels = std::string(TTFIT_SOURCE_DIR) + "/configs/models/";

std::filesystem::path TempDir() {
  auto d = std::filesystem::temp_directory_path() / ("ttfit_cli_" + std::to_string(::getpid()));
  std::filesystem::create_directories(d);
  return d;
}

TEST(CliFrf, WritesCsvWithHeaderAndExpectedPeak) {
  const auto out = TempDir() / "frf.csv";
  const CmdResult r = Exec("frf " + kModels + "dyno_2dof.yaml --fmin 1 --fmax 50 --points 491 --out " + out.string());
  ASSERT_EQ(r.code, 0) << r.out;
  std::ifstream in(out);
  std::string header;
  std::getline(in, header);
  EXPECT_EQ(header, "frequency_Hz,ttfrf,phase_deg");
  double f, m, ph, fpk = 0, mpk = 0;
  char c1, c2;
  int rows = 0;
  while (in >> f >> c1 >> m >> c2 >> ph) {
    ++rows;
    if (m > mpk) mpk = m, fpk = f;
  }
  EXPECT_EQ(rows, 491);
  EXPECT_NEAR(fpk, 22.2, 0.1);          // the 2-DOF shaft mode (Table 2.1, text: ~22 Hz)
  EXPECT_GT(mpk, 30.0);                 // lightly damped: the text measured a peak of ~37
  EXPECT_FALSE(std::filesystem::exists(out.string() + ".tmp"));
}

TEST(CliModes, PrintsJsonWithRigidModeMarked) {
  const CmdResult r = Exec("modes " + kModels + "ptva_sun.yaml");
  ASSERT_EQ(r.code, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  ASSERT_TRUE(j.is_array());
  ASSERT_EQ(j.size(), 3u);  // rigid + two coupled shaft/absorber modes
  EXPECT_TRUE(j[0]["rigid"].get<bool>());
  for (size_t i = 1; i < j.size(); ++i) {
    EXPECT_EQ(j[i]["kind"], "oscillatory");
    EXPECT_GT(j[i]["zeta"].get<double>(), 0.0);
  }
}

TEST(CliErrors, BadModelIsExitTwoWithOneLineNamingTheFile) {
  const auto bad = TempDir() / "bad.yaml";
  std::ofstream(bad) << "model: x\nnodes:\n  a: {inertia: -1}\nelements: {}\n";
  const auto out = TempDir() / "never.csv";
  const CmdResult r = Exec("frf " + bad.string() + " --out " + out.string());
  EXPECT_EQ(r.code, 2);
  EXPECT_EQ(std::count(r.out.begin(), r.out.end(), '\n'), 1) << r.out;
  EXPECT_NE(r.out.find("bad.yaml:3: nodes.a.inertia: inertia must be > 0"), std::string::npos) << r.out;
  EXPECT_FALSE(std::filesystem::exists(out));
  EXPECT_FALSE(std::filesystem::exists(out.string() + ".tmp"));
}

TEST(CliErrors, HelpAndUsage) {
  EXPECT_EQ(Exec("frf --help").code, 0);
  EXPECT_EQ(Exec("modes --help").code, 0);
  EXPECT_EQ(Exec("frf").code, 2);                 // missing model
  EXPECT_EQ(Exec("frf /nonexistent.yaml").code, 2);
}

}  // namespace

namespace {

// frf --plan --point: the tones, operating point and records of a plan point. On the tri-tone
// campaign the multi-tone TTFRF differs from the one-tone-per-record reading of the same tones.
TEST(CliFrf, PlanPointGivesItsTonesAndRecords) {
  const std::string dir = std::string(TTFIT_SOURCE_DIR) + "/configs/campaigns/tritone_td_locked/";
  const auto out = TempDir() / "frf_plan.csv";
  const CmdResult r = Exec("frf " + dir + "truth.yaml --plan " + dir + "plan.yaml --point 2000rpm --out " + out.string());
  ASSERT_EQ(r.code, 0) << r.out;
  std::ifstream in(out);
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "frequency_Hz,ttfrf,phase_deg");
  int rows = 0;
  double mag_36 = 0;
  while (std::getline(in, line)) {
    ++rows;
    double f = 0, m = 0;
    ASSERT_EQ(std::sscanf(line.c_str(), "%lf,%lf", &f, &m), 2) << line;
    if (f == 36) mag_36 = m;
  }
  EXPECT_EQ(rows, 75);  // every tone of the plan, once
  const auto single = TempDir() / "frf_single.csv";
  ASSERT_EQ(Exec("frf " + dir + "truth.yaml --freqs 36 --speed 2000 --mean-torque 150 --amplitude 10 --out " + single.string()).code, 0);
  std::ifstream s(single);
  std::getline(s, line);
  std::getline(s, line);
  double f = 0, m1 = 0;
  ASSERT_EQ(std::sscanf(line.c_str(), "%lf,%lf", &f, &m1), 2);
  EXPECT_GT(std::abs(m1 / mag_36 - 1.0), 0.5);  // the 36 Hz tone shares its record with 12 Hz
  // One-line errors, exit 2, no file.
  const std::vector<std::string> bads = {"--plan " + dir + "plan.yaml", "--point 2000rpm",
                                         "--plan " + dir + "plan.yaml --point x",
                                         "--plan " + dir + "plan.yaml --point 2000rpm --speed 5",
                                         "--plan " + dir + "plan.yaml --point 2000rpm --freqs 3"};
  for (const std::string& bad : bads) {
    const auto o = TempDir() / "frf_bad.csv";
    const CmdResult b = Exec("frf " + dir + "truth.yaml " + bad + " --out " + o.string());
    EXPECT_EQ(b.code, 2) << bad << ": " << b.out;
    EXPECT_NE(b.out.find("ttfit frf: error:"), std::string::npos) << b.out;
    EXPECT_FALSE(std::filesystem::exists(o)) << bad;
  }
}

}  // namespace
