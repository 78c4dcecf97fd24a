// Design checks of the shipped synthetic campaigns (configs/campaigns/<name>/):
//  1. the truth model of each locked campaign, run through the linear describing-function
//     TTFRF at every plan point and evaluated by half-power on the plan's tones, gives the
//     dissertation's test-side fn within 5 % and zeta within 25 % (issue 4;
//     tests/reference/tables/table_3_4_to_3_8_modal_errors.csv), except where the README
//     documents a looser design check: the shipped data (time-domain `ttfit synth`, checked in
//     shipped_datasets_test.cpp at 5 % / 25 %) is what the issue requires, and for the campaigns
//     whose stick-slip friction was tuned on the time-domain virtual test the describing
//     function no longer meets 25 % on zeta at every speed (damper_cpa_locked: zeta within 50 %;
//     one_stage_cd_locked at 2000 rpm: no lower half-power point in the DF TTFRF);
//  2. each baseline differs from its truth only by the documented parameters (tuned values the
//     fit must move) and the documented hidden effects (elements/nodes only in the truth).
#include "estimation/modal/modal.hpp"
#include "estimation/signal/test_plan.hpp"
#include "models/assembly.hpp"
#include "models/linear.hpp"
#include "models/model_loader.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <numbers>
#include <set>
#include <sstream>
#include <string>
#include <vector>

namespace ttfit {
namespace {

const std::string kCampaigns = std::string(TTFIT_SOURCE_DIR) + "/configs/campaigns/";

struct TestValue {
  double fn_Hz, zeta;
};

// hardware -> speed_rpm -> test fn, zeta (Tables 3.4-3.8).
std::map<std::string, std::map<int, TestValue>> LoadDissertationTestValues() {
  std::ifstream in(std::string(TTFIT_SOURCE_DIR) + "/tests/reference/tables/table_3_4_to_3_8_modal_errors.csv");
  EXPECT_TRUE(in.good());
  std::map<std::string, std::map<int, TestValue>> out;
  std::string line;
  std::getline(in, line);  // header: hardware,speed_rpm,fn_test_Hz,fn_model_Hz,zeta_test,...
  while (std::getline(in, line)) {
    std::vector<std::string> c;
    std::stringstream ss(line);
    for (std::string cell; std::getline(ss, cell, ',');) c.push_back(cell);
    if (c.size() < 5) continue;
    out[c[0]][std::stoi(c[1])] = {std::stod(c[2]), std::stod(c[4])};
  }
  return out;
}

struct LockedCase {
  std::string campaign;
  std::string hardware;            // row key of the dissertation table
  modal::FrequencyBand band;       // where the damper peak is (excludes the 1 Hz controller mode)
  std::set<int> zeta_not_physical; // speeds where the README documents that the DF TTFRF has no half-power zeta
  double zeta_tolerance = 0.25;    // relative; looser (documented in the README) where tuned in the time domain
};

class LockedCampaign : public ::testing::TestWithParam<LockedCase> {};

TEST_P(LockedCampaign, TruthMatchesDissertationTestModalValues) {
  const LockedCase& c = GetParam();
  const auto table = LoadDissertationTestValues();
  ASSERT_TRUE(table.count(c.hardware)) << c.hardware;
  const models::Model model = models::LoadModel(kCampaigns + c.campaign + "/truth.yaml");
  const signal::TestPlan plan = signal::LoadTestPlan(kCampaigns + c.campaign + "/plan.yaml");
  ASSERT_EQ(plan.points.size(), table.at(c.hardware).size());
  for (const signal::OperatingPoint& p : plan.points) {
    const int rpm = static_cast<int>(std::lround(p.speed_rpm));
    ASSERT_TRUE(table.at(c.hardware).count(rpm)) << c.campaign << " speed " << rpm;
    const TestValue test = table.at(c.hardware).at(rpm);
    const models::OperatingPoint op{p.speed_rpm * std::numbers::pi / 30.0, p.mean_torque_Nm, p.amplitude_Nm};
    const models::Assembly a(*model.network, model.parameters.values(), op);
    const models::Ttfrf h = models::ComputeTtfrf(a, plan.frequencies_Hz);
    modal::HalfPowerOptions opt;
    opt.band = c.band;
    const modal::HalfPowerResult hp = modal::ComputeHalfPower({h.frequency_Hz, h.magnitude}, opt);
    std::printf("%-20s %5d rpm  fn %6.3f Hz (test %5.2f)  zeta %s (test %.3f)\n", c.campaign.c_str(), rpm, hp.fn_Hz,
                test.fn_Hz, hp.zeta ? std::to_string(*hp.zeta).c_str() : "none", test.zeta);
    EXPECT_NEAR(hp.fn_Hz / test.fn_Hz, 1.0, 0.05)
        << c.campaign << " " << rpm << " rpm: fn " << hp.fn_Hz << " Hz vs test " << test.fn_Hz;
    if (c.zeta_not_physical.count(rpm)) {
      // Documented: the DF TTFRF's broad, shallow bump has no half-power point there (the
      // time-domain dataset has one); the metric must say so rather than return a number.
      EXPECT_NE(hp.status, modal::ModalStatus::Ok) << c.campaign << " " << rpm << " rpm";
      EXPECT_FALSE(hp.zeta.has_value());
      continue;
    }
    ASSERT_TRUE(hp.zeta.has_value()) << c.campaign << " " << rpm << " rpm: " << hp.message;
    EXPECT_NEAR(*hp.zeta / test.zeta, 1.0, c.zeta_tolerance)
        << c.campaign << " " << rpm << " rpm: zeta " << *hp.zeta << " vs test " << test.zeta;
    EXPECT_GE(hp.tones_in_bandwidth, 3u) << c.campaign << " " << rpm << " rpm: peak not resolved by the plan";
  }
}

INSTANTIATE_TEST_SUITE_P(
    Campaigns, LockedCampaign,
    ::testing::Values(LockedCase{"one_stage_td_locked", "one_stage_td", {5, 20}, {}},
                      LockedCase{"two_stage_td_locked", "two_stage_td", {5, 20}, {}},
                      // arc guide friction at 1800/2000 rpm tuned on the time-domain data, where
                      // stick-slip damps less than the DF predicts (DF zeta +41 %/+29 %, data +7 %/-9 %)
                      LockedCase{"damper_cpa_locked", "damper_with_cpa", {5, 25}, {}, 0.5},
                      // two sticking segments tuned on the time-domain data; at 2000 rpm the DF
                      // TTFRF's bump has no lower half-power point (data: zeta 0.566 vs 0.557)
                      LockedCase{"one_stage_cd_locked", "one_stage_cd", {2.5, 15}, {2000}}),
    [](const auto& info) { return info.param.campaign; });

// ------------------------------------------------------------------ baseline vs truth

struct DiffCase {
  std::string campaign;
  std::vector<std::string> changed;      // parameter prefixes whose values (or table knots) differ
  std::vector<std::string> truth_only;   // hidden elements / nodes present only in the truth
};

bool HasPrefix(const std::string& path, const std::string& name) {
  if (path.rfind(name, 0) != 0) return false;
  return path.size() == name.size() || path[name.size()] == '.' || path[name.size()] == '[';
}
bool Matches(const std::string& path, const std::vector<std::string>& names) {
  for (const auto& n : names)
    if (HasPrefix(path, n)) return true;
  return false;
}

class BaselineVsTruth : public ::testing::TestWithParam<DiffCase> {};

TEST_P(BaselineVsTruth, DiffersOnlyByDocumentedParametersAndHiddenEffects) {
  const DiffCase& c = GetParam();
  const models::Model truth = models::LoadModel(kCampaigns + c.campaign + "/truth.yaml");
  const models::Model base = models::LoadModel(kCampaigns + c.campaign + "/baseline.yaml");
  std::map<std::string, double> t, b;
  for (int i = 0; i < truth.parameters.size(); ++i) t[truth.parameters.info(i).path] = truth.parameters[i];
  for (int i = 0; i < base.parameters.size(); ++i) b[base.parameters.info(i).path] = base.parameters[i];

  std::set<std::string> changed_seen;
  for (const auto& [path, v] : b) {
    EXPECT_FALSE(Matches(path, c.truth_only)) << c.campaign << ": hidden " << path << " is in the baseline";
    if (Matches(path, c.changed)) {
      for (const auto& n : c.changed)
        if (HasPrefix(path, n)) changed_seen.insert(n);
      continue;
    }
    ASSERT_TRUE(t.count(path)) << c.campaign << ": baseline parameter " << path << " missing in the truth";
    EXPECT_DOUBLE_EQ(t.at(path), v) << c.campaign << ": undocumented difference at " << path;
  }
  std::set<std::string> hidden_seen;
  for (const auto& [path, v] : t) {
    if (b.count(path) || Matches(path, c.changed)) continue;
    EXPECT_TRUE(Matches(path, c.truth_only)) << c.campaign << ": truth-only parameter " << path << " undocumented";
    for (const auto& n : c.truth_only)
      if (HasPrefix(path, n)) hidden_seen.insert(n);
  }
  // Every documented change really is a change, and every hidden element really exists.
  for (const auto& n : c.changed) {
    bool differs = false;
    for (const auto& [path, v] : t)
      if (HasPrefix(path, n) && (!b.count(path) || b.at(path) != v)) differs = true;
    for (const auto& [path, v] : b)
      if (HasPrefix(path, n) && !t.count(path)) differs = true;
    EXPECT_TRUE(differs) << c.campaign << ": documented change " << n << " is not a change";
  }
  for (const auto& n : c.truth_only)
    EXPECT_TRUE(hidden_seen.count(n) || truth.parameters.Find(n + ".inertia").has_value())
        << c.campaign << ": hidden " << n << " not in the truth";
}

INSTANTIATE_TEST_SUITE_P(
    Campaigns, BaselineVsTruth,
    ::testing::Values(
        DiffCase{"one_stage_td_locked", {"damper.stiffness", "damper_fric.torque"}, {"atf_damping"}},
        DiffCase{"two_stage_td_locked",
                 {"stage1.stiffness", "stage1_fric.torque", "stage2.stiffness", "stage2_loss.damping",
                  "stage2_fric.torque"},
                 {"atf_damping"}},
        DiffCase{"damper_cpa_locked",
                 {"arc_spring.stiffness", "cpa.order", "cpa.damping", "straight_damping.damping",
                  "straight_fric.torque"},
                 {"arc_mid", "arc_stick", "arc_stick_loss", "arc_stick_fric", "arc_guide_fric"}},
        DiffCase{"one_stage_cd_locked", {"damper.stiffness", "damper_damping.damping", "damper_fric.torque"},
                 {"spring_mid", "stick_mid", "damper_stick", "stick_fric", "damper_stick2", "stick_fric2"}},
        DiffCase{"dyno_2dof", {"J1.inertia", "J2.inertia", "shaft.stiffness", "shaft.damping"}, {}},
        DiffCase{"ptva_sun", {"J1.inertia", "J2.inertia", "shaft.stiffness"}, {}},
        DiffCase{"ptva_ring", {"J1.inertia", "J2.inertia", "shaft.stiffness"}, {}},
        DiffCase{"open_tc_a", {}, {"flow"}},
        DiffCase{"open_tc_b", {}, {"flow"}},
        DiffCase{"open_tc_c", {}, {"flow"}},
        DiffCase{"open_tc_d", {"converter.capacity_factor"}, {}},
        DiffCase{"cpa_unmodified", {"arc_spring.stiffness", "straight_spring.stiffness", "cpa.order", "cpa.damping"}, {}},
        DiffCase{"cpa_pinned_straight_spring", {"arc_spring.stiffness", "cpa.order", "cpa.damping"}, {}},
        DiffCase{"cpa_pinned_cpa", {"arc_spring.stiffness", "straight_spring.stiffness", "cpa.order"}, {}}),  // CPA held
    [](const auto& info) { return info.param.campaign; });

// The chapter-2 dyno: truth shaft mode in the measured 22-23 Hz (section 2.6), baseline at the
// design natural frequency 21.78 Hz (Table 2.1 design column), both from the eigenvalues.
TEST(Dyno2dofCampaign, TruthAndBaselineShaftModes) {
  auto shaft_mode = [](const std::string& file) {
    const models::Model m = models::LoadModel(kCampaigns + "dyno_2dof/" + file);
    const models::Assembly a(*m.network, m.parameters.values(), models::OperatingPoint{0, 0, 10});
    for (const models::Mode& mode : models::ComputeModes(models::ComputeStateSpace(a)))
      if (mode.kind == "oscillatory") return mode.fn_Hz;
    return 0.0;
  };
  const double truth = shaft_mode("truth.yaml");
  EXPECT_GT(truth, 22.0);
  EXPECT_LT(truth, 23.0);
  EXPECT_NEAR(shaft_mode("baseline.yaml"), 21.78, 0.02 * 21.78);
}

}  // namespace
}  // namespace ttfit
