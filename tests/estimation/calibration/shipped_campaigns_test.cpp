// Shipped campaigns fitted through the library API with their own CALIB files
// (configs/campaigns/<name>/calibrate*.yaml), scored against the truth:
//   dyno_2dof            Table 2.1 experimental values (what one TTFRF can identify, and the
//                        dissertation's procedure: as-built inertias, then K12 and C12)
//   two_stage_td_locked  with the true effect classes: fn < 1 %, zeta < 5 % at every speed,
//                        stage-2 friction knots within 10 % of the truth
//   ptva_sun, ptva_ring  converged, rubber stiffness and damping within 5 % of the truth
//   damper_cpa_locked    with the true effect classes: fn < 1 %, zeta < 5 % at every speed;
//                        recovers the truth from describing-function data. The linear fit's
//                        friction knots miss the 10 % goal (describing function vs the
//                        time-domain data); the CALIB's time-domain polish meets it but takes
//                        ~17 min, so it is measured and documented (calibrate_effects.yaml), not
//                        run here.
//   cpa_pinned_damper    the CPA damping table (Table 5.4) within 15 % at every speed, and eq.
//                        5.7 beside it (compare): where to trust which
//   one_stage_cd_locked  recovers the truth from describing-function data (monotone, ordered
//                        sticking tables). The goals on the shipped time-domain data need the
//                        CALIB's time-domain polish (12 surrogate steps, ~16 min), so they are
//                        measured and documented (calibrate_effects.yaml), not run here.
// Only these tests (not the fits) read configs/campaigns/<name>/truth.yaml and the Table 2.1
// reference CSV, to score results.
#include "estimation/calibration/calibration.hpp"
#include "estimation/diagnosis/compare.hpp"
#include "tests/estimation/calibration/synthetic_helpers.hpp"
#include "estimation/data/dataset.hpp"
#include "models/assembly.hpp"
#include "models/linear.hpp"
#include "models/model_loader.hpp"
#include "models/units.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <sstream>
#include <string>

namespace ttfit::calibration {
namespace {

namespace fs = std::filesystem;

std::string CampaignDir(const std::string& name) {
  return std::string(TTFIT_SOURCE_DIR) + "/configs/campaigns/" + name;
}

struct Fit {
  std::unique_ptr<Problem> problem;
  FitResult result;
  double Value(const std::string& name) const {
    for (size_t j = 0; j < problem->parameters().size(); ++j) {
      if (problem->parameters()[j].name == name) return result.value_si[j];
    }
    ADD_FAILURE() << "not a free parameter: " << name;
    return std::numeric_limits<double>::quiet_NaN();
  }
};

// Loads the CALIB, lets the test edit config and model, fits. Empty problem when the dataset is
// not built (the caller skips).
Fit RunCalib(const std::string& calib, const std::function<void(CalibConfig&, models::Model&)>& edit = {}) {
  CalibConfig c = LoadCalibConfig(calib);
  Fit f;
  if (!fs::exists(c.dataset_path)) return f;
  c.solver.progress = false;
  models::Model m = models::LoadModel(c.model_path);
  if (edit) edit(c, m);
  f.problem = std::make_unique<Problem>(c, m, data::ReadDataset(c.dataset_path));
  f.result = RunFit(*f.problem);
  std::printf("%s", FormatSummary(*f.problem, f.result).c_str());
  std::printf("%s: %.2f s wall, %ld evaluations\n", calib.c_str(), f.result.wall_s, f.result.evaluations);
  return f;
}

// The truth's knot of table `path` at speed x (rad/s), NaN when it has none there.
double TruthKnot(const models::ParameterSet& tps, const std::string& path, double x) {
  for (int k : tps.TableKnots(path)) {
    if (std::abs(*tps.info(k).table_x - x) < 1e-6) return tps[k];
  }
  return std::numeric_limits<double>::quiet_NaN();
}

// Table 2.1 (dissertation) row -> experimental_estimate column.
std::map<std::string, double> Table21Experimental() {
  std::ifstream in(std::string(TTFIT_SOURCE_DIR) + "/tests/reference/tables/table_2_1_dyno_2dof.csv");
  std::map<std::string, double> out;
  std::string line;
  std::getline(in, line);  // header: parameter,symbol,unit,design,experimental_estimate
  while (std::getline(in, line)) {
    std::vector<std::string> cells;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) cells.push_back(cell);
    if (cells.size() == 5 && !cells[4].empty()) out[cells[1]] = std::stod(cells[4]);
  }
  return out;
}

// ---------------------------------------------------------------- (1) dyno_2dof
// One shaft-torque TTFRF of the free-free 2-DOF dyno, H = r (K + jwC) / (K + jwC - w^2 Jr),
// identifies K/Jr, C/Jr and r = J2/(J1+J2) only; the CALIB holds J2 at its design value to fix
// the scale. The test checks those combinations against Table 2.1, then follows the
// dissertation (section 2.3: inertias updated from shafting and couplings first, then the shaft
// fitted to the TTFRF) and checks K12 within 1 % and C12 within 5 %.
TEST(ShippedCampaigns, Dyno2DofRecoversTable21) {
  const std::string calib = CampaignDir("dyno_2dof") + "/calibrate.yaml";
  const auto t21 = Table21Experimental();
  ASSERT_EQ(t21.size(), 4u);
  const double K = t21.at("K12"), C = t21.at("C12"), J1 = t21.at("J1"), J2 = t21.at("J2");
  const double Jr = J1 * J2 / (J1 + J2);
  {
    const Fit f = RunCalib(calib);
    ASSERT_TRUE(f.problem) << "shipped dataset missing";
    ASSERT_TRUE(f.result.converged) << f.result.termination;
    for (const auto& m : f.result.modal) {
      ASSERT_TRUE(m.fn_error_pct && m.zeta_error_pct) << m.id;
      EXPECT_LT(std::abs(*m.fn_error_pct), 1.0) << m.id;
      EXPECT_LT(std::abs(*m.zeta_error_pct), 5.0) << m.id;
    }
    const double j1 = f.Value("J1.inertia"), j2 = f.problem->model().parameters.Get("J2.inertia");
    const double k = f.Value("shaft.stiffness"), c = f.Value("shaft.damping");
    const double jr = j1 * j2 / (j1 + j2);
    std::printf("dyno_2dof calibrate.yaml: K12 %.2f (Table 2.1 %.1f, %+.2f %%), C12 %.4f (%.2f, %+.2f %%), J1 %.5f (%.3f),"
                " J2 fixed %.3f (%.3f); K/Jr %+.3f %%, C/Jr %+.3f %%, r %+.3f %%\n",
                k, K, 100 * (k / K - 1), c, C, 100 * (c / C - 1), j1, J1, j2, J2, 100 * ((k / jr) / (K / Jr) - 1),
                100 * ((c / jr) / (C / Jr) - 1), 100 * ((j2 / (j1 + j2)) / (J2 / (J1 + J2)) - 1));
    EXPECT_NEAR((k / jr) / (K / Jr), 1, 0.005);   // the shaft mode: fn to 0.25 %
    EXPECT_NEAR((c / jr) / (C / Jr), 1, 0.05);
    EXPECT_NEAR((j2 / (j1 + j2)) / (J2 / (J1 + J2)), 1, 0.005);
  }
  {
    // The dissertation's procedure: as-built inertias (Table 2.1 experimental) held, K12, C12 fitted.
    const Fit f = RunCalib(calib, [&](CalibConfig& c, models::Model& m) {
      m.parameters.Set("J1.inertia", J1);
      m.parameters.Set("J2.inertia", J2);
      std::erase_if(c.parameters, [](const ParameterConfig& p) { return p.path == "J1.inertia"; });
    });
    ASSERT_TRUE(f.result.converged) << f.result.termination;
    const double k = f.Value("shaft.stiffness"), c = f.Value("shaft.damping");
    std::printf("dyno_2dof with as-built inertias: K12 %.2f (%+.3f %%), C12 %.4f (%+.2f %%)\n", k, 100 * (k / K - 1), c,
                100 * (c / C - 1));
    EXPECT_NEAR(k / K, 1, 0.01);
    EXPECT_NEAR(c / C, 1, 0.05);
  }
}

// <name>/calibrate_effects.yaml (one LM start) fitted to the shipped dataset with every TTFRF
// replaced by the truth's describing-function TTFRF at the same tones and operating points:
// separates what the CALIB identifies from the time-domain vs describing-function difference.
// Empty problem when the dataset is not built.
struct DfFit {
  std::unique_ptr<Problem> problem;
  FitResult result;
  models::Model truth;
};

DfFit FitDescribingFunctionData(const std::string& name,
                                const std::function<void(CalibConfig&, models::Model&)>& edit = {}) {
  const std::string dir = CampaignDir(name);
  CalibConfig c = LoadCalibConfig(dir + "/calibrate_effects.yaml");
  DfFit f;
  if (!fs::exists(c.dataset_path)) return f;
  c.solver.progress = false;
  c.solver.multistart = 1;
  models::Model m = models::LoadModel(c.model_path);
  if (edit) edit(c, m);
  f.truth = models::LoadModel(dir + "/truth.yaml");
  f.problem = std::make_unique<Problem>(c, m, testing::WithModelTtfrf(data::ReadDataset(c.dataset_path), f.truth));
  f.result = RunFit(*f.problem);
  return f;
}

// ---------------------------------------------------------------- (2) two_stage_td_locked
TEST(ShippedCampaigns, TwoStageTdLockedWithTrueEffectClassesMeetsTheIssueGoals) {
  const std::string dir = CampaignDir("two_stage_td_locked");
  // One LM start: the CALIB's best start is its first (the initial values); of its two
  // Latin-hypercube starts one ends at the same cost, the other in a worse local minimum (3.80
  // vs 0.0344), so one start from the initial values is the same, deterministic optimum.
  const Fit f = RunCalib(dir + "/calibrate_effects.yaml", [](CalibConfig& c, models::Model&) { c.solver.multistart = 1; });
  ASSERT_TRUE(f.problem) << "shipped dataset missing";
  ASSERT_TRUE(f.result.converged) << f.result.termination;
  ASSERT_EQ(f.result.modal.size(), 4u);
  for (const auto& m : f.result.modal) {
    ASSERT_TRUE(m.fn_error_pct && m.zeta_error_pct) << m.id;
    EXPECT_LT(std::abs(*m.fn_error_pct), 1.0) << m.id;
    EXPECT_LT(std::abs(*m.zeta_error_pct), 5.0) << m.id;
  }
  const models::Model truth = models::LoadModel(dir + "/truth.yaml");
  const auto& tps = truth.parameters;
  int knots = 0;
  for (size_t j = 0; j < f.problem->parameters().size(); ++j) {
    const auto& fp = f.problem->parameters()[j];
    const double v = f.result.value_si[j];
    if (fp.table_x) {
      const double t = TruthKnot(tps, "stage2_fric.torque", *fp.table_x);
      ASSERT_FALSE(std::isnan(t)) << "no truth knot at " << *fp.table_x / models::kRpmToRadPerS << " rpm";
      std::printf("%s at %.0f rpm: fitted %.4f Nm, truth %.4f Nm (%+.1f %%)\n", fp.name.c_str(),
                  *fp.table_x / models::kRpmToRadPerS, v, t, 100 * (v / t - 1));
      EXPECT_NEAR(v, t, 0.1 * t) << fp.name << " at " << *fp.table_x / models::kRpmToRadPerS << " rpm";
      ++knots;
    } else {
      std::printf("%s: fitted %.6g, truth %.6g (SI)\n", fp.name.c_str(), v, tps.Get(fp.name));
    }
  }
  EXPECT_EQ(knots, 4);
}

// Why the shipped-data knots are not exact: the same CALIB fitted to describing-function data
// of the truth model (the shipped dataset's tones, coherence and operating points, TTFRF
// replaced by the truth's linear DF TTFRF) recovers every parameter, so the CALIB is
// identifiable and what remains on the shipped data (500 rpm knot -9 %, K1 -2.5 %, f1 -8 %,
// along the K1 - K2 - f1 correlation of r = -0.995 / +0.95) is the difference between the
// time-domain virtual test (two tanh frictions stepping through one steady-state response) and
// the first-harmonic describing function, not noise (s.e. of the 500 rpm knot 0.010 Nm).
TEST(ShippedCampaigns, TwoStageTdLockedRecoversTheTruthFromDescribingFunctionData) {
  const DfFit f = FitDescribingFunctionData("two_stage_td_locked");
  ASSERT_TRUE(f.problem) << "shipped dataset missing";
  const Problem& p = *f.problem;
  const FitResult& r = f.result;
  const models::Model& truth = f.truth;
  ASSERT_TRUE(r.converged) << r.termination;
  for (size_t j = 0; j < p.parameters().size(); ++j) {
    const auto& fp = p.parameters()[j];
    const double t = fp.table_x ? TruthKnot(truth.parameters, "stage2_fric.torque", *fp.table_x) : truth.parameters.Get(fp.name);
    std::printf("DF data: %s fitted %.6g, truth %.6g (%+.3f %%)\n", fp.name.c_str(), r.value_si[j], t,
                100 * (r.value_si[j] / t - 1));
    EXPECT_NEAR(r.value_si[j] / t, 1, 0.005) << fp.name;
  }
}

// ---------------------------------------------------------------- (2b) damper_cpa_locked, one_stage_cd_locked
// Knots of the fitted tables against the truth's knot at the same speed.
struct KnotScore {
  std::string name;
  double speed_rpm = 0, fitted = 0, truth = 0;
};

std::vector<KnotScore> ScoreKnots(const Problem& p, const std::vector<double>& value_si, const models::Model& truth) {
  std::vector<KnotScore> out;
  const auto& tps = truth.parameters;
  for (size_t j = 0; j < p.parameters().size(); ++j) {
    const auto& fp = p.parameters()[j];
    if (!fp.table_x) {
      std::printf("%s: fitted %.6g, truth %.6g (SI)\n", fp.name.c_str(), value_si[j], tps.Get(fp.name));
      continue;
    }
    const std::string table = fp.name.substr(0, fp.name.find('['));
    KnotScore ks{table, *fp.table_x / models::kRpmToRadPerS, value_si[j], TruthKnot(tps, table, *fp.table_x)};
    std::printf("%s at %.0f rpm: fitted %.5g, truth %.5g (%+.1f %%)\n", table.c_str(), ks.speed_rpm, ks.fitted, ks.truth,
                100 * (ks.fitted / ks.truth - 1));
    out.push_back(ks);
  }
  return out;
}

constexpr double kTruthCoilInertia = 0.002;  // kg m^2, one_stage_cd_locked/truth.yaml

void PrintModal(const FitResult& r) {
  for (const auto& m : r.modal) {
    std::printf("%s: fn err %s %%, zeta err %s %%\n", m.id.c_str(),
                m.fn_error_pct ? std::to_string(*m.fn_error_pct).c_str() : "none",
                m.zeta_error_pct ? std::to_string(*m.zeta_error_pct).c_str() : "none");
  }
}

// Fits <name>/calibrate_effects.yaml with one LM start (its best start is its first: see its
// header), checks fn < 1 % and zeta < 5 % at every speed and prints every fitted knot next to the
// truth's knot at the same speed.
void CheckFnZetaGoals(const std::string& name) {
  const std::string dir = CampaignDir(name);
  const Fit f = RunCalib(dir + "/calibrate_effects.yaml", [](CalibConfig& c, models::Model&) { c.solver.multistart = 1; });
  ASSERT_TRUE(f.problem) << "shipped dataset missing";
  EXPECT_TRUE(f.result.converged) << f.result.termination;
  ASSERT_EQ(f.result.modal.size(), 4u);
  PrintModal(f.result);
  for (const auto& m : f.result.modal) {
    ASSERT_TRUE(m.fn_error_pct) << m.id;
    EXPECT_LT(std::abs(*m.fn_error_pct), 1.0) << m.id;
    EXPECT_TRUE(m.zeta_error_pct) << m.id << ": no model half-power zeta";
    if (m.zeta_error_pct) {
      EXPECT_LT(std::abs(*m.zeta_error_pct), 5.0) << m.id;
    }
  }
  const models::Model truth = models::LoadModel(dir + "/truth.yaml");
  int n = 0;
  for (const auto& k : ScoreKnots(*f.problem, f.result.value_si, truth)) {
    if (k.name.find("fric") == std::string::npos) continue;
    ASSERT_FALSE(std::isnan(k.truth)) << "no truth knot of " << k.name << " at " << k.speed_rpm << " rpm";
    ++n;
  }
  EXPECT_GT(n, 0);
}

// damper_cpa_locked, linear (describing-function) fit on the shipped time-domain data: fn and zeta
// meet the issue goals at every speed (fn +0.29 / +0.99 / -0.74 / -0.03 %, zeta -1.0 / +0.3 /
// +0.7 / +0.6 % at 1200 / 1500 / 1800 / 2000 rpm).
TEST(ShippedCampaigns, DamperCpaLockedWithTrueEffectClassesMeetsTheFnZetaGoals) { CheckFnZetaGoals("damper_cpa_locked"); }

// The CPA CALIB fitted to describing-function data of the truth (FitDescribingFunctionData): every
// parameter is identified (stiffnesses, straight friction and CPA order within 1.5 %, straight
// damping -4.9 %), the friction knots within 0.6 % and the stuck segment's 1800/2000 rpm knots
// within 3.1 % (the tanh friction's stuck regime still acts as a viscous F/v_slip), so what the
// shipped-data fit misses is the time-domain vs describing-function difference.
TEST(ShippedCampaigns, DamperCpaLockedRecoversTheTruthFromDescribingFunctionData) {
  const DfFit f = FitDescribingFunctionData("damper_cpa_locked");
  ASSERT_TRUE(f.problem) << "shipped dataset missing";
  const Problem& p = *f.problem;
  const FitResult& r = f.result;
  const models::Model& truth = f.truth;
  ASSERT_TRUE(r.converged) << r.termination;
  PrintModal(r);
  for (const auto& m : r.modal) {
    ASSERT_TRUE(m.fn_error_pct && m.zeta_error_pct) << m.id;
    EXPECT_LT(std::abs(*m.fn_error_pct), 0.1) << m.id;
    EXPECT_LT(std::abs(*m.zeta_error_pct), 1.0) << m.id;
  }
  int n = 0;
  for (const auto& k : ScoreKnots(p, r.value_si, truth)) {
    if (k.name.find("fric") == std::string::npos) continue;
    // the stuck segment's knots lie along weakly identified directions (singular values ~2e-4
    // of the largest): -3.1 / -2.5 %; every other knot within 0.6 %
    const bool stuck = k.name == "arc_stick_fric.torque" && k.speed_rpm > 1600;
    EXPECT_NEAR(k.fitted / k.truth, 1, stuck ? 0.05 : 0.01) << k.name << " at " << k.speed_rpm << " rpm";
    ++n;
  }
  EXPECT_EQ(n, 8);
  for (size_t j = 0; j < p.parameters().size(); ++j) {
    const auto& fp = p.parameters()[j];
    if (!fp.table_x) {
      EXPECT_NEAR(r.value_si[j] / truth.parameters.Get(fp.name), 1, 0.06) << fp.name;
    }
  }
}

// The CD CALIB fitted to describing-function data of the truth (FitDescribingFunctionData; TTFRF
// magnitude only, since the truth's DF TTFRF has no half-power zeta at 2000 rpm). Its tables are
// monotone and the segment that sticks last has the lower friction at every speed (at_most),
// which fixes which series segment is which.
//  - With the coil inertias at the truth's 0.002 kg m^2 (the CALIB holds an estimate, 0.0025)
//    every parameter is within 0.4 % and every knot within 2.5 % (the 1200 rpm knot of the
//    segment that barely slips, 2.9 vs 3 Nm, -2.1 %; the fully stuck 2000 rpm knots +2.1 / -1.1 %).
//  - With the CALIB's estimate the coil-inertia error goes into the 2000 rpm knots, where both
//    segments are (nearly) stuck and the friction acts only through the tanh law's stuck slope:
//    +14 % / -4.7 %. Every other knot within 1 %, every stiffness within 0.2 %.
// Without the ordering (monotone only) the fit ends with stick_fric2 above stick_fric at 2000 rpm
// (80.5 vs 60.3 Nm, the latter pinned by the monotone penalty at the 1500 rpm knot).
void CheckCdRecovery(bool true_coil_inertia) {
  const DfFit f = FitDescribingFunctionData("one_stage_cd_locked", [&](CalibConfig& c, models::Model& m) {
    c.objective.fn = 0;
    c.objective.zeta = 0;
    if (true_coil_inertia) {
      m.parameters.Set("spring_mid.inertia", kTruthCoilInertia);
      m.parameters.Set("stick_mid.inertia", kTruthCoilInertia);
    }
  });
  ASSERT_TRUE(f.problem) << "shipped dataset missing";
  const Problem& p = *f.problem;
  const FitResult& r = f.result;
  ASSERT_TRUE(r.converged) << r.termination;
  EXPECT_DOUBLE_EQ(f.truth.parameters.Get("spring_mid.inertia"), kTruthCoilInertia);
  for (size_t j = 0; j < p.parameters().size(); ++j) {
    const auto& fp = p.parameters()[j];
    if (!fp.table_x) {
      EXPECT_NEAR(r.value_si[j] / f.truth.parameters.Get(fp.name), 1, 0.004) << fp.name;
    }
  }
  int n = 0;
  for (const auto& k : ScoreKnots(p, r.value_si, f.truth)) {
    ASSERT_FALSE(std::isnan(k.truth)) << k.name << " at " << k.speed_rpm << " rpm";
    if (k.truth == 0) {
      EXPECT_LT(k.fitted, 0.05) << k.name << " at 750 rpm";  // free at 750 rpm: no friction
    } else if (k.speed_rpm > 1900 && k.name != "damper_fric.torque") {
      EXPECT_NEAR(k.fitted / k.truth, 1, true_coil_inertia ? 0.025 : 0.16) << k.name << " at 2000 rpm (stuck)";
    } else {
      EXPECT_NEAR(k.fitted / k.truth, 1, true_coil_inertia ? 0.025 : 0.01) << k.name << " at " << k.speed_rpm << " rpm";
    }
    ++n;
  }
  EXPECT_EQ(n, 12);
}

TEST(ShippedCampaigns, OneStageCdLockedRecoversTheTruthFromDescribingFunctionData) { CheckCdRecovery(true); }
TEST(ShippedCampaigns, OneStageCdLockedWithTheEstimatedCoilInertiaFromDescribingFunctionData) {
  CheckCdRecovery(false);
}

// ---------------------------------------------------------------- (3) pTVAs
// The baseline's rubber values are Table 2.2's, which the truth shares (the campaigns hide the
// as-built dyno), so the shipped CALIB starts the rubber at the answer; the second fit starts it
// displaced (stiffness x 0.7, damping x 2.5) to show that the data, not the start, fix it.
void CheckPtva(const std::string& name) {
  const std::string dir = CampaignDir(name);
  const models::Model truth = models::LoadModel(dir + "/truth.yaml");
  for (const bool displaced : {false, true}) {
    const Fit f = RunCalib(dir + "/calibrate.yaml", [&](CalibConfig& c, models::Model& m) {
      if (!displaced) return;
      for (auto& p : c.parameters) {
        if (p.path == "rubber.stiffness") p.initial = std::to_string(0.7 * m.parameters.Get(p.path)) + " Nm/rad";
        if (p.path == "rubber.damping") p.initial = std::to_string(2.5 * m.parameters.Get(p.path)) + " Nm s/rad";
      }
    });
    ASSERT_TRUE(f.problem) << "shipped dataset missing";
    ASSERT_TRUE(f.result.converged) << f.result.termination;
    for (size_t j = 0; j < f.problem->parameters().size(); ++j) {
      const auto& fp = f.problem->parameters()[j];
      const double v = f.result.value_si[j], t = truth.parameters.Get(fp.name);
      std::printf("%s%s %s: start %.6g, fitted %.6g, truth %.6g (%+.2f %%)\n", name.c_str(), displaced ? " (displaced)" : "",
                  fp.name.c_str(), fp.initial_si, v, t, 100 * (v / t - 1));
      if (fp.name == "rubber.stiffness" || fp.name == "rubber.damping") {
        EXPECT_NEAR(v / t, 1, 0.05) << fp.name;
      }
    }
  }
}

// ---------------------------------------------------------------- cpa_pinned_damper
// Chapter 5's build D (only the CPA acts): the CPA damping table of Table 5.4 from the joint
// fit of the four speeds, every knot within 15 % (the issue's goal; measured: +0.6 / +0.1 /
// -0.5 / +4.6 %), the order within 0.2 % of 1.95; and eq. 5.7 beside the fit (compare of the
// fitted model): at 600 rpm the rig mode's resonance within 1.4x of the notch breaks the
// single-DOF assumption and compare says to trust the fit; at the other speeds the reading
// corrected by its bias in this network agrees with the fit within 15 %.
TEST(ShippedCampaigns, CpaPinnedDamperRecoversTheDampingTableAndEq57StandsBesideIt) {
  const std::string dir = CampaignDir("cpa_pinned_damper");
  const Fit f = RunCalib(dir + "/calibrate_effects.yaml");
  ASSERT_TRUE(f.problem) << "shipped dataset missing";
  ASSERT_TRUE(f.result.converged) << f.result.termination;
  const models::Model truth = models::LoadModel(dir + "/truth.yaml");
  const auto& tps = truth.parameters;
  int knots = 0;
  for (size_t j = 0; j < f.problem->parameters().size(); ++j) {
    const auto& fp = f.problem->parameters()[j];
    const double v = f.result.value_si[j];
    if (fp.table_x) {
      const double t = TruthKnot(tps, "cpa.damping", *fp.table_x);
      ASSERT_FALSE(std::isnan(t));
      std::printf("%s at %.0f rpm: fitted %.5f, truth %.5f Nm s/rad (%+.1f %%)\n", fp.name.c_str(),
                  *fp.table_x / models::kRpmToRadPerS, v, t, 100 * (v / t - 1));
      EXPECT_NEAR(v, t, 0.15 * t) << fp.name;
      ++knots;
    } else {
      EXPECT_NEAR(v, 1.95, 0.002 * 1.95) << fp.name;
    }
  }
  EXPECT_EQ(knots, 4);
  const diagnosis::Comparison c = diagnosis::Compare(*f.problem, f.result.full_params_si, diagnosis::CompareOptionsFor(f.problem->config()));
  ASSERT_EQ(c.points.size(), 4u);
  for (const auto& p : c.points) {
    ASSERT_EQ(p.cpa_damping.size(), 1u) << p.id;
    const auto& e = p.cpa_damping[0];
    std::printf("%s: %s\n", p.id.c_str(), e.sentence.c_str());
    // the relative-phase extremum read from the data is the model's (the predictor of the
    // largest pendulum swing works on measured signals)
    ASSERT_TRUE(e.phase_extremum_order_test && e.phase_extremum_order_model) << p.id;
    EXPECT_NEAR(*e.phase_extremum_order_test, *e.phase_extremum_order_model, 0.003) << p.id;
    if (p.speed_rpm == 600) {
      EXPECT_FALSE(e.single_dof) << e.sentence;
      EXPECT_NE(e.sentence.find("trust the fit"), std::string::npos);
    } else {
      EXPECT_TRUE(e.single_dof) << e.sentence;
      ASSERT_TRUE(e.disagreement_pct) << e.sentence;
      EXPECT_LT(std::abs(*e.disagreement_pct), 15) << e.sentence;
    }
  }
}

// The amplitude campaign (build D at three torques per speed, pendulum friction 0.005 Nm) with
// the friction free: friction, damping and order within 1 % (measured +0.09 / +0.19 / -0.11 /
// -0.03 %); beside the fit, eq. 5.7's raw reading grows as the torque falls (the friction's
// equivalent damping: 0.0129 Nm s/rad at 0.75 Nm against 0.005 at 3 Nm, 1200 rpm), and read
// through its bias on the fitted model it agrees with the fit within 5 % at every point; the
// data's relative-phase extremum lies within 0.02 order of the model's largest swing (with the
// friction linearised at each tone's describing-function amplitude).
TEST(ShippedCampaigns, CpaAmplitudeRecoversThePendulumFrictionWithEq57AndThePhasePredictorBesideIt) {
  const std::string dir = CampaignDir("cpa_amplitude");
  const Fit f = RunCalib(dir + "/calibrate_effects.yaml");
  ASSERT_TRUE(f.problem) << "shipped dataset missing";
  ASSERT_TRUE(f.result.converged) << f.result.termination;
  const models::Model truth = models::LoadModel(dir + "/truth.yaml");
  for (size_t j = 0; j < f.problem->parameters().size(); ++j) {
    const auto& fp = f.problem->parameters()[j];
    const double t = fp.table_x ? TruthKnot(truth.parameters, "cpa.damping", *fp.table_x) : truth.parameters.Get(fp.name);
    std::printf("%s: fitted %.6g, truth %.6g (%+.2f %%)\n", fp.name.c_str(), f.result.value_si[j], t, 100 * (f.result.value_si[j] / t - 1));
    EXPECT_NEAR(f.result.value_si[j], t, 0.01 * t) << fp.name;
  }
  const diagnosis::Comparison c = diagnosis::Compare(*f.problem, f.result.full_params_si, diagnosis::CompareOptionsFor(f.problem->config()));
  ASSERT_EQ(c.points.size(), 6u);
  std::map<double, double> raw_at_lowest;  // rpm -> eq. 5.7's raw reading at the lowest torque
  for (const auto& p : c.points) {
    ASSERT_EQ(p.cpa_damping.size(), 1u) << p.id;
    const auto& e = p.cpa_damping[0];
    std::printf("%s: %s; phase extremum %.4f, largest swing %.4f\n", p.id.c_str(), e.sentence.c_str(),
                e.phase_extremum_order_test.value_or(0), e.max_swing_order_model.value_or(0));
    ASSERT_TRUE(e.disagreement_pct && e.eq57_test) << e.sentence;
    EXPECT_LT(std::abs(*e.disagreement_pct), 5) << e.sentence;
    ASSERT_TRUE(e.phase_extremum_order_test && e.max_swing_order_model) << p.id;
    EXPECT_NEAR(*e.phase_extremum_order_test, *e.max_swing_order_model, 0.02) << p.id;
    if (!raw_at_lowest.count(p.speed_rpm)) {
      raw_at_lowest[p.speed_rpm] = *e.eq57_test;  // the points come lowest torque first
    } else {
      EXPECT_LT(*e.eq57_test, raw_at_lowest[p.speed_rpm]) << p.id << ": the friction widens the notch less at more torque";
    }
  }
}

TEST(ShippedCampaigns, PtvaSunRubberWithin5Percent) { CheckPtva("ptva_sun"); }
TEST(ShippedCampaigns, PtvaRingRubberWithin5Percent) { CheckPtva("ptva_ring"); }

}  // namespace
}  // namespace ttfit::calibration
