// `ttfit simulate`'s integrator and tolerance options reach the integrator: Modelica's First
// example (configs/models/msl_first.yaml) simulated by the CLI with BDF at tight absolute
// tolerances stays inside the Modelica Association's 2e-3 reference tube
// (tests/reference/msl/First.csv), and so does the fixed-step RK4 path at a fine interval;
// the tolerances change the result (they are not ignored), and the fixed step moves the worst
// pointwise error by less than 1 % of the tube.
#include "tests/reference/msl/tube.hpp"
#include "tests/cli/run_command.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <cstdio>
#include <string>

namespace {

using ttfit::testing::RunCommand;
using ttfit::testing::TempPath;

const std::string kBin = TTFIT_BINARY;
const std::string kSrc = TTFIT_SOURCE_DIR;

// The CLI's CSV of the First example over the reference's 1 s at 0.5 ms.
ttfit::reference::Csv Simulate(const std::string& options, const std::string& name) {
  const auto out = TempPath("simulate", name + ".csv");
  std::string text;
  const std::string signals = "damper.phi_rel,damper.w_rel,inertia3.phi,inertia3.w";
  const int rc = RunCommand(kBin + " simulate " + kSrc + "/configs/models/msl_first.yaml --duration 1 --interval 0.0005 --signals " +
                                signals + " " + options + " --out " + out.string(),
                            &text);
  EXPECT_EQ(rc, 0) << text;
  const auto csv = ttfit::reference::ReadCsv(out.string());
  std::filesystem::remove(out);
  return csv;
}

// The largest pointwise error over every signal, in units of the tube's half-height.
double WorstInTube(const ttfit::reference::Csv& ours) {
  const auto ref = ttfit::reference::ReadCsv(kSrc + "/tests/reference/msl/First.csv");
  double worst = 0;
  for (size_t k = 1; k < ref.names.size(); ++k) {
    const auto col = std::find(ours.names.begin(), ours.names.end(), ref.names[k]);
    EXPECT_NE(col, ours.names.end()) << ref.names[k];
    if (col == ours.names.end()) continue;
    const auto& v = ours.cols[static_cast<size_t>(col - ours.names.begin())];
    // ours at the reference's (unique) times: they lie on the 0.5 ms grid
    std::vector<double> ut = ref.cols[0];
    ut.erase(std::unique(ut.begin(), ut.end()), ut.end());
    std::vector<double> at;
    for (double t : ut) {
      const long i = std::lround(t / 0.0005);
      EXPECT_NEAR(ours.cols[0][static_cast<size_t>(i)], t, 1e-12);
      at.push_back(v[static_cast<size_t>(i)]);
    }
    const auto tube = ttfit::reference::CompareTube(ref.cols[0], ref.cols[k], ut, at, 2e-3);
    EXPECT_EQ(tube.violations, 0) << ref.names[k];
    worst = std::max(worst, tube.worst_strict);
  }
  return worst;
}

double MaxDifference(const ttfit::reference::Csv& a, const ttfit::reference::Csv& b) {
  double d = 0;
  for (size_t k = 1; k < a.cols.size(); ++k) {
    for (size_t i = 0; i < a.cols[k].size(); ++i) d = std::max(d, std::abs(a.cols[k][i] - b.cols[k][i]));
  }
  return d;
}

TEST(CliSimulate, IntegratorAndTolerancesReachTheIntegratorAndStayInTheReferenceTube) {
  const auto loose = Simulate("--rtol 1e-4", "loose");
  const auto tight = Simulate("--integrator bdf --rtol 1e-9 --atol-angle 1e-12 --atol-speed 1e-10", "tight");
  const auto rk4 = Simulate("--integrator rk4", "rk4");
  const auto dflt = Simulate("", "default");
  const auto atol = Simulate("--atol-angle 1e-14 --atol-speed 1e-12", "atol");
  const double w_tight = WorstInTube(tight), w_rk4 = WorstInTube(rk4);
  std::printf("worst |err| / tube half-height: bdf tight %.4g, rk4 %.4g; loose - tight %.3g, default - atol %.3g, "
              "default - rk4 %.3g\n", w_tight, w_rk4, MaxDifference(loose, tight), MaxDifference(dflt, atol),
              MaxDifference(dflt, rk4));
  EXPECT_LT(w_tight, 1.0);
  EXPECT_LT(w_rk4, 1.0);
  EXPECT_LT(std::abs(w_rk4 - w_tight), 0.01);       // the fixed step moves the worst error by < 1 % of the tube
  EXPECT_GT(MaxDifference(loose, tight), 1e-4);     // the tolerances are used (rtol 1e-4 against 1e-9: 4e-3)
  EXPECT_GT(MaxDifference(dflt, atol), 1e-9);       // the absolute ones alone too
  EXPECT_GT(MaxDifference(dflt, rk4), 1e-9);        // and rk4 is another integrator, not BDF
}

}  // namespace
