// The regression suite's comparison (benchmarks/regression/compare.hpp): a deliberately
// worsened accuracy figure and a lost rank fail; changes inside the tolerance, better figures,
// informational figures and time do not; a rank that disappears fails.
#include "benchmarks/regression/compare.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <string>

namespace {

using nlohmann::json;
using ttfit::regression::Compare;

json RunOf(double param_pct, double rms_db, json rank, double evaluations, double seconds) {
  json figures = {{"param_error_max_pct", param_pct}, {"rms_db", rms_db}, {"evaluations", evaluations}};
  if (!rank.is_null()) figures["true_effect_rank"] = rank;
  return {{"format", "ttfit-regression"},
          {"cases", json::array({{{"id", "case"}, {"figures", figures}, {"seconds", seconds}}})}};
}

const ttfit::regression::Change& Find(const std::vector<ttfit::regression::Change>& c, const std::string& figure) {
  return *std::find_if(c.begin(), c.end(), [&](const auto& x) { return x.figure == figure; });
}

TEST(RegressionCompare, TheSameRunPassesAndSlowerTimeOrMoreEvaluationsNeverFail) {
  const json base = RunOf(1.0, 0.04, 1, 1000, 10);
  const auto c = Compare(base, RunOf(1.0, 0.04, 1, 5000, 50));
  EXPECT_TRUE(std::none_of(c.begin(), c.end(), [](const auto& x) { return x.fails; }));
  EXPECT_NE(ttfit::regression::FormatChanges(c, base, RunOf(1.0, 0.04, 1, 5000, 50)).find("5.00x"), std::string::npos);
}

TEST(RegressionCompare, AWorsenedAccuracyFigureFailsBeyondItsToleranceOnly) {
  const json base = RunOf(1.0, 0.04, 1, 1000, 10);
  // 10 % of the baseline, at least 0.1 percentage point / 0.005 dB
  EXPECT_FALSE(Find(Compare(base, RunOf(1.09, 0.044, 1, 1000, 10)), "param_error_max_pct").fails);
  EXPECT_FALSE(Find(Compare(base, RunOf(1.09, 0.044, 1, 1000, 10)), "rms_db").fails);
  const auto worse = Compare(base, RunOf(1.5, 0.06, 1, 1000, 10));
  EXPECT_TRUE(Find(worse, "param_error_max_pct").fails);
  EXPECT_EQ(Find(worse, "param_error_max_pct").verdict, "WORSE");
  EXPECT_TRUE(Find(worse, "rms_db").fails);
  // a signed error is judged by its magnitude: -1.5 % is as bad as +1.5 %
  EXPECT_TRUE(Find(Compare(base, RunOf(-1.5, 0.04, 1, 1000, 10)), "param_error_max_pct").fails);
  EXPECT_EQ(Find(Compare(base, RunOf(0.2, 0.04, 1, 1000, 10)), "param_error_max_pct").verdict, "better");
  // a figure that is not a number any more (a fit that failed) is worse
  EXPECT_TRUE(Find(Compare(base, RunOf(NAN, 0.04, 1, 1000, 10)), "param_error_max_pct").fails);
}

TEST(RegressionCompare, ALostRankFails) {
  const json base = RunOf(1.0, 0.04, 1, 1000, 10);
  EXPECT_EQ(Find(Compare(base, RunOf(1.0, 0.04, 2, 1000, 10)), "true_effect_rank").verdict, "LOST RANK");
  EXPECT_TRUE(Find(Compare(base, RunOf(1.0, 0.04, 2, 1000, 10)), "true_effect_rank").fails);
  // the true effect no longer among the candidates at all
  const auto gone = Compare(base, RunOf(1.0, 0.04, json(nullptr), 1000, 10));
  EXPECT_EQ(Find(gone, "true_effect_rank").verdict, "missing");
  EXPECT_TRUE(Find(gone, "true_effect_rank").fails);
  // a better rank is good news
  EXPECT_FALSE(Find(Compare(RunOf(1.0, 0.04, 3, 1000, 10), RunOf(1.0, 0.04, 1, 1000, 10)), "true_effect_rank").fails);
}

TEST(RegressionCompare, APropertyThatStopsHoldingFails) {
  auto with = [](double holds) {
    json r = RunOf(1.0, 0.04, 1, 1000, 10);
    r["cases"][0]["figures"]["no_false_finding_holds"] = holds;
    return r;
  };
  EXPECT_EQ(Find(Compare(with(1), with(0)), "no_false_finding_holds").verdict, "BROKEN");
  EXPECT_TRUE(Find(Compare(with(1), with(0)), "no_false_finding_holds").fails);
  EXPECT_FALSE(Find(Compare(with(1), with(1)), "no_false_finding_holds").fails);
  EXPECT_EQ(Find(Compare(with(0), with(1)), "no_false_finding_holds").verdict, "better");
  EXPECT_FALSE(Find(Compare(with(0), with(0)), "no_false_finding_holds").fails);  // never held: not a regression
  const auto gone = Compare(with(1), RunOf(1.0, 0.04, 1, 1000, 10));
  EXPECT_EQ(Find(gone, "no_false_finding_holds").verdict, "missing");
  EXPECT_TRUE(Find(gone, "no_false_finding_holds").fails);
}

TEST(RegressionCompare, CasesTheBaselineLacksAreNewAndCasesTheRunSkipsAreNotCompared) {
  json run = RunOf(1.0, 0.04, 1, 1000, 10);
  run["cases"][0]["id"] = "another";
  const auto c = Compare(RunOf(1.0, 0.04, 1, 1000, 10), run);
  ASSERT_FALSE(c.empty());
  EXPECT_TRUE(std::all_of(c.begin(), c.end(), [](const auto& x) { return x.verdict == "new" && !x.fails; }));
}

}  // namespace
