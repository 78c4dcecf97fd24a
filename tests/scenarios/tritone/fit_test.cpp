// The tri-tone campaign's effect model (configs/campaigns/tritone_td_locked/
// calibrate_effects.yaml) fitted by the linear multi-tone describing function alone, no
// time-domain polish, against the shipped virtual-test data (40 dB SNR): every friction knot
// within 3 % of the truth (datasets/tritone_td_locked.truth.yaml: 1 / 2.5 / 4 / 6 Nm at
// 750 / 1250 / 1500 / 2000 rpm) and fn within 1 %, zeta within 5 % of the data at every speed.
// The same fit with each tone taken as played alone (no grouping) is far off, and says why.
#include "estimation/calibration/calibration.hpp"
#include "estimation/data/dataset.hpp"
#include "models/model_loader.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

namespace ttfit::calibration {
namespace {

const std::string kCalib =
    std::string(TTFIT_SOURCE_DIR) + "/configs/campaigns/tritone_td_locked/calibrate_effects.yaml";

struct Outcome {
  std::unique_ptr<Problem> problem;
  FitResult result;
  double Value(const std::string& name) const {
    for (size_t j = 0; j < problem->parameters().size(); ++j) {
      if (problem->parameters()[j].name == name) return result.value_si[j];
    }
    ADD_FAILURE() << "not a free parameter: " << name;
    return std::nan("");
  }
};

Outcome RunFit(CalibConfig c, data::Dataset d) {
  c.solver.progress = false;
  Outcome o;
  o.problem = std::make_unique<Problem>(c, models::LoadModel(c.model_path), std::move(d));
  o.result = calibration::RunFit(*o.problem);
  std::printf("%s", FormatSummary(*o.problem, o.result).c_str());
  std::printf("wall %.1f s, %ld evaluations\n", o.result.wall_s, o.result.evaluations);
  return o;
}

const double kTruthKnots_Nm[] = {1.0, 2.5, 4.0, 6.0};

TEST(TritoneFit, LinearMultiToneFitRecoversEveryFrictionKnot) {
  const CalibConfig c = LoadCalibConfig(kCalib);
  const Outcome o = RunFit(c, data::ReadDataset(c.dataset_path));
  ASSERT_TRUE(o.result.converged) << o.result.termination;
  for (int k = 0; k < 4; ++k) {
    const double v = o.Value("damper_fric.torque[" + std::to_string(k) + "]");
    EXPECT_NEAR(v / kTruthKnots_Nm[k], 1.0, 0.03) << "knot " << k << ": " << v << " Nm";
  }
  EXPECT_NEAR(o.Value("damper.stiffness") / (17.0 * 180.0 / M_PI), 1.0, 0.01);  // 17 Nm/deg, SI
  ASSERT_EQ(o.result.modal.size(), 4u);
  for (const auto& m : o.result.modal) {
    ASSERT_TRUE(m.fn_error_pct && m.zeta_error_pct) << m.id;
    EXPECT_LT(std::abs(*m.fn_error_pct), 1.0) << m.id;
    EXPECT_LT(std::abs(*m.zeta_error_pct), 5.0) << m.id;
  }
}

// The finite-difference columns start from their base point's multi-tone state, and the base
// evaluations start cold: the iterates must not depend on how the columns were scheduled.
TEST(TritoneFit, TheFitIsTheSameOnOneThreadAsOnTwo) {
  CalibConfig c = LoadCalibConfig(kCalib);
  c.solver.multistart = 1;
  c.solver.max_iterations = 3;
  const data::Dataset d = data::ReadDataset(c.dataset_path);
  c.solver.threads = 1;
  const Outcome one = RunFit(c, d);
  c.solver.threads = 2;
  const Outcome two = RunFit(c, d);
  ASSERT_EQ(one.result.value_si.size(), two.result.value_si.size());
  for (size_t j = 0; j < one.result.value_si.size(); ++j) EXPECT_EQ(one.result.value_si[j], two.result.value_si[j]) << j;
  EXPECT_EQ(one.result.cost, two.result.cost);
}

TEST(TritoneFit, WithoutTheGroupingEachToneIsTakenAloneAndTheFitSaysSo) {
  CalibConfig c = LoadCalibConfig(kCalib);
  c.plan_path.clear();
  data::Dataset d = data::ReadDataset(c.dataset_path);
  for (auto& p : d.points) p.record.clear(), p.tone_phase_deg.clear();
  const Outcome o = RunFit(c, std::move(d));
  bool warned = false;
  for (const auto& w : o.result.warnings) warned = warned || w.find("played alone") != std::string::npos;
  EXPECT_TRUE(warned);
  double worst = 0;
  for (int k = 0; k < 4; ++k) {
    worst = std::max(worst, std::abs(o.Value("damper_fric.torque[" + std::to_string(k) + "]") / kTruthKnots_Nm[k] - 1));
  }
  EXPECT_GT(worst, 0.10);  // the single-tone form misreads the friction by more than 10 %
}

}  // namespace
}  // namespace ttfit::calibration

namespace ttfit::calibration {
namespace {

bool WarnsPlayedAlone(const Problem& p) {
  for (const auto& w : p.warnings()) {
    if (w.find("played alone") != std::string::npos) return true;
  }
  return false;
}

TEST(TritoneFit, TheNoGroupingWarningOnlyWhenNothingGivesTheGrouping) {
  // The stepped-sine campaign's dataset carries its record column (one tone per record): no
  // plan is needed to know each tone was played alone. Without the column, the warning.
  CalibConfig c = LoadCalibConfig(std::string(TTFIT_SOURCE_DIR) + "/configs/campaigns/one_stage_td_locked/calibrate.yaml");
  c.plan_path.clear();
  data::Dataset d = data::ReadDataset(c.dataset_path);
  ASSERT_FALSE(d.points[0].record.empty());
  EXPECT_FALSE(WarnsPlayedAlone(Problem(c, models::LoadModel(c.model_path), d)));
  for (auto& p : d.points) p.record.clear(), p.tone_phase_deg.clear();
  EXPECT_TRUE(WarnsPlayedAlone(Problem(c, models::LoadModel(c.model_path), d)));
}

}  // namespace
}  // namespace ttfit::calibration
