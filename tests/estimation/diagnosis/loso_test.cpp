// Leave-one-speed-out prediction (estimation/diagnosis/loso.hpp) on a two-inertia rig whose
// shaft stiffness is a table over speed, measured perfectly or with noise:
//   - a stiffness that follows a straight line in speed: the table (its knots started 5 % off),
//     refitted without each speed and its knot there predicted from the neighbours (between them,
//     or extrapolated beyond the ends), predicts every left-out speed exactly; a constant
//     stiffness fitted to the same data does not;
//   - a constant true stiffness measured with noise: the table fits the noise better in sample,
//     but predicts the left-out speeds worse than the constant: memorising is not rewarded.
#include "estimation/calibration/fit.hpp"
#include "estimation/diagnosis/loso.hpp"
#include "models/model_loader.hpp"
#include "tests/estimation/calibration/synthetic_helpers.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

namespace ttfit::diagnosis {
namespace {

const std::vector<double> kSpeeds = {1000, 1500, 2000, 2500};

std::string Rig(const std::string& stiffness) {
  return "model: loso_rig\n"
         "nodes:\n"
         "  J1: {inertia: 0.05 kg m^2}\n"
         "  J2: {inertia: 0.5 kg m^2}\n"
         "elements:\n"
         "  shaft: {type: spring, between: [J1, J2], stiffness: " + stiffness + "}\n"
         "  loss: {type: damper, between: [J1, J2], damping: 0.5 Nm s/rad}\n"
         "excitation: {node: J1}\n"
         "sensors:\n"
         "  T_shaft: {torque_of: shaft}\n"
         "ttfrf: {output: T_shaft}\n";
}

std::string Table(const std::vector<double>& k) {
  std::string s = "{table: {speed: [1000 rpm, 1500 rpm, 2000 rpm, 2500 rpm], stiffness: [";
  for (size_t i = 0; i < k.size(); ++i) s += (i ? ", " : "") + std::to_string(k[i]) + " Nm/rad";
  return s + "]}}";
}

calibration::CalibConfig StiffnessCalib(bool table) {
  calibration::CalibConfig c;
  c.source = "loso.yaml";
  c.dataset_path = "synthetic.h5";
  c.solver.progress = false;
  c.solver.multistart = 1;
  c.solver.include_initial = true;
  if (table) {
    calibration::TableConfig t;
    t.prefix = "shaft.stiffness";
    t.lower = "500 Nm/rad";
    t.upper = "3000 Nm/rad";
    t.where = "loso.yaml: tables[0]";
    c.tables.push_back(t);
  } else {
    calibration::ParameterConfig p;
    p.path = "shaft.stiffness";
    p.lower = "500 Nm/rad";
    p.upper = "3000 Nm/rad";
    p.where = "loso.yaml: parameters[0]";
    c.parameters.push_back(p);
  }
  return c;
}

// The model fitted to `data` (its fitted values in the model), and its data RSS.
std::pair<models::Model, double> Fitted(const calibration::CalibConfig& c, const models::Model& start, const data::Dataset& data) {
  const calibration::FitOutcome out = calibration::Fit(c, start, data);
  EXPECT_TRUE(out.result.converged) << out.summary.BriefReport();
  return {calibration::FittedModel(*out.problem, out.result), out.result.rss};
}

TEST(LeaveOneSpeedOut, ATableOnAStraightLinePredictsEveryLeftOutSpeedAConstantDoesNot) {
  const models::Model truth = models::LoadModelFromString(Rig(Table({1200, 1300, 1400, 1500})), "truth.yaml");
  const data::Dataset data = calibration::testing::PerfectDataset(truth, kSpeeds, calibration::testing::Tones(5, 60, 1));

  // from knots 5 % off the line: each refit puts the others back on it, and the left-out knot is
  // predicted from them (were it not, it would keep its 5 % and miss its speed)
  const models::Model off = models::LoadModelFromString(Rig(Table({1260, 1365, 1470, 1575})), "off.yaml");
  const LeaveOneSpeedOut table = ComputeLeaveOneSpeedOut(StiffnessCalib(true), off, data, 2);
  ASSERT_TRUE(table.ok()) << table.failure;
  ASSERT_EQ(table.speeds.size(), 4u);
  EXPECT_EQ(table.refits, 4);
  for (size_t i = 0; i < 4; ++i) {
    EXPECT_EQ(table.speeds[i].speed_rpm, kSpeeds[i]);
    EXPECT_EQ(table.speeds[i].points, std::vector<std::string>{std::to_string(static_cast<int>(kSpeeds[i])) + "rpm"});
    // the knot at the left-out speed: predicted from the other three, on the line
    EXPECT_EQ(table.speeds[i].held, std::vector<std::string>{"shaft.stiffness[" + std::to_string(i) + "]"});
    EXPECT_LT(table.speeds[i].rms_db, 1e-6) << kSpeeds[i] << " rpm";
  }

  const models::Model constant_start = models::LoadModelFromString(Rig("1350 Nm/rad"), "constant.yaml");
  const auto [constant, rss] = Fitted(StiffnessCalib(false), constant_start, data);
  EXPECT_GT(rss, 0);
  const LeaveOneSpeedOut flat = ComputeLeaveOneSpeedOut(StiffnessCalib(false), constant, data, 2);
  ASSERT_TRUE(flat.ok()) << flat.failure;
  for (const auto& s : flat.speeds) EXPECT_TRUE(s.held.empty());
  EXPECT_GT(flat.rms_db, 0.1);             // a constant misses a stiffness that changes by 25 %
  EXPECT_LT(table.rss, 1e-9 * flat.rss);
}

// The left-out points' own tone noise is common to both predictions and dominates their RSS, so
// one noise draw can go either way: over 30 draws the table must predict worse in at least 20
// (a coin does that 5 % of the time; measured: 24) and by more on average, while fitting better
// in sample in every one.
TEST(LeaveOneSpeedOut, ATableThatFitsNoisePredictsTheLeftOutSpeedsWorseThanTheConstant) {
  const models::Model truth = models::LoadModelFromString(Rig("1350 Nm/rad"), "truth.yaml");
  const models::Model table_start = models::LoadModelFromString(Rig(Table({1350, 1350, 1350, 1350})), "table.yaml");
  int worse = 0;
  double excess = 0;
  for (std::uint64_t seed = 1; seed <= 30; ++seed) {
    data::Dataset data = calibration::testing::PerfectDataset(truth, kSpeeds, calibration::testing::Tones(5, 60, 1));
    std::mt19937_64 rng(seed);
    std::normal_distribution<double> noise(0.0, 0.02);  // 0.17 dB per tone
    for (auto& p : data.points) {
      for (double& h : p.ttfrf) h *= std::exp(noise(rng));
    }
    const auto [table_fit, table_rss] = Fitted(StiffnessCalib(true), table_start, data);
    const auto [flat_fit, flat_rss] = Fitted(StiffnessCalib(false), truth, data);
    EXPECT_LT(table_rss, flat_rss) << "seed " << seed;  // in sample, four knots follow the noise
    const LeaveOneSpeedOut table = ComputeLeaveOneSpeedOut(StiffnessCalib(true), table_fit, data, 2);
    const LeaveOneSpeedOut flat = ComputeLeaveOneSpeedOut(StiffnessCalib(false), flat_fit, data, 2);
    ASSERT_TRUE(table.ok()) << table.failure;
    ASSERT_TRUE(flat.ok()) << flat.failure;
    worse += table.rss > flat.rss ? 1 : 0;
    excess += (table.rss - flat.rss) / 30;
  }
  EXPECT_GE(worse, 20);
  EXPECT_GT(excess, 0);
}

TEST(LeaveOneSpeedOut, OneSpeedHasNothingToLeaveOut) {
  const models::Model truth = models::LoadModelFromString(Rig("1350 Nm/rad"), "truth.yaml");
  const data::Dataset data = calibration::testing::PerfectDataset(truth, {1500}, calibration::testing::Tones(5, 60, 1));
  const LeaveOneSpeedOut l = ComputeLeaveOneSpeedOut(StiffnessCalib(false), truth, data, 1);
  EXPECT_FALSE(l.ok());
  EXPECT_EQ(l.failure, "one test speed only: nothing to leave out");
}

}  // namespace
}  // namespace ttfit::diagnosis
