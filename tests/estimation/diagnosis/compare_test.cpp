// ttfit compare (estimation/diagnosis/compare): closed-form checks.
//
//     T_in -> [J1] ==K,C== [J2]        shaft torque over input torque:
//     H = r (K + jwC) / (K + jwC - w^2 Jr),  Jr = J1 J2/(J1+J2),  r = J2/(J1+J2)
//     fn = sqrt(K/Jr)/(2 pi) = 21.8 Hz, zeta = C / (2 sqrt(K Jr)) = 0.057
//
// A model against data made from itself has zero residuals; a stiffness error of +x % moves fn
// by sqrt(1 + x) - 1 (and zeta by 1/sqrt(1 + x) - 1) at every speed, a constant trend; data
// whose stiffness falls with speed as K/(1 + b n)^2 give an fn error 100 b n, a rising trend of
// slope 100 b per 1000 rpm. The H1 sigma is checked against its closed form and a Monte Carlo
// of block averages; compare.json reads back to the in-memory numbers for every shipped CALIB.
#include "estimation/diagnosis/compare.hpp"

#include "estimation/calibration/calibration.hpp"
#include "tests/estimation/calibration/synthetic_helpers.hpp"
#include "models/assembly.hpp"
#include "models/linear.hpp"
#include "models/model_loader.hpp"
#include "models/units.hpp"

#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <complex>
#include <filesystem>
#include <random>

namespace ttfit::diagnosis {
namespace {

using ::testing::HasSubstr;

constexpr const char* kModel = R"(model: shaft_2dof
nodes:
  J1: {inertia: 0.067 kg m^2}
  J2: {inertia: 1.34 kg m^2}
elements:
  shaft: {type: spring_damper, between: [J1, J2], stiffness: 1195 Nm/rad, damping: 1 Nm s/rad}
excitation: {node: J1}
sensors:
  T_shaft: {torque_of: shaft}
ttfrf: {output: T_shaft}
)";

models::Model Model() { return models::LoadModelFromString(kModel, "shaft_2dof.yaml"); }

std::vector<double> Tones(double f0, double f1, double df) {
  std::vector<double> f;
  for (int i = 0; f0 + i * df <= f1 + 1e-9; ++i) f.push_back(f0 + i * df);
  return f;
}

// The model's own linear TTFRF at each speed, with the stiffness of `stiffness_at(speed)`.
data::Dataset Dataset(const std::vector<double>& speeds, const std::function<double(double)>& stiffness_at,
                      double coherence = 0.9999) {
  data::Dataset ds;
  ds.hardware = "synthetic";
  for (double s : speeds) {
    models::Model m = Model();
    m.parameters.Set("shaft.stiffness", stiffness_at(s));
    data::MeasuredPoint p;
    p.id = fmt::format("{:g}rpm", s);
    p.output_speed_rpm = s;
    p.dynamic_torque_Nm = 10;
    p.frequency_Hz = Tones(10, 35, 0.1);
    if (coherence >= 0) p.coherence.assign(p.frequency_Hz.size(), coherence);
    const models::Assembly a(*m.network, m.parameters.values(), {s * models::kRpmToRadPerS, 0, 10});
    const models::Ttfrf t = models::ComputeTtfrf(a, p.frequency_Hz);
    p.ttfrf = t.magnitude;
    p.phase_deg = t.phase_deg;
    ds.points.push_back(std::move(p));
  }
  return ds;
}

calibration::CalibConfig Config(const std::string& extra = "") {
  return calibration::ParseCalibConfig(
      "model: shaft_2dof.yaml\ndataset: synthetic.h5\nbands: [10, 35]\n"
      "parameters:\n"
      "  - {path: shaft.stiffness, lower: 500 Nm/rad, upper: 3000 Nm/rad, prior: \"1195 ± 10 Nm/rad\"}\n"
      "  - {path: shaft.damping, initial: 1 Nm s/rad, lower: 0.01 Nm s/rad, upper: 20 Nm s/rad}\n"
      "objective: {magnitude_db: 1, mode_band: [15, 30]}\n" +
          extra,
      "calib.yaml", "");
}

const double kK = 1195;
const std::vector<double> kSpeeds = {500, 1000, 1500, 2000};

std::vector<double> Initial(const calibration::Problem& p) {
  const auto u = p.InitialScaled();
  return p.FullParams(u.data());
}

const Trend& TrendOf(const Comparison& c, const std::string& feature) {
  for (const auto& t : c.trends) {
    if (t.feature == feature) return t;
  }
  throw std::runtime_error("no trend " + feature);
}

TEST(CompareSigma, H1SigmaIsTheClosedForm) {
  // gamma^2 = 0.9, n_d = 3: sqrt(0.1 / 5.4) = 0.136083
  const ToneSigma s = H1Sigma(0.9, 3);
  EXPECT_NEAR(s.relative, std::sqrt(0.1 / 5.4), 1e-15);
  EXPECT_NEAR(s.db, 20 / std::log(10.0) * std::sqrt(0.1 / 5.4), 1e-14);
  EXPECT_NEAR(s.db, 1.18199, 1e-5);
  EXPECT_NEAR(s.phase_deg, 7.7970, 1e-4);
  EXPECT_EQ(H1Sigma(1.0, 3).db, 0.0);
  EXPECT_TRUE(std::isinf(H1Sigma(0.0, 3).db));
}

// The formula is the large-n_d approximation for H1 from n_d independent blocks: a Monte Carlo
// of X ~ CN(0,1), Y = H X + N at gamma^2 = 0.8 and n_d = 32 scatters |H1|/|H| and its phase
// by the predicted sigma within 10 %.
TEST(CompareSigma, H1SigmaMatchesAMonteCarloOfBlockAverages) {
  std::mt19937_64 rng(7);
  std::normal_distribution<double> g(0, std::sqrt(0.5));
  const std::complex<double> h(0.6, -0.8);  // |H| = 1
  const double gamma2 = 0.8, noise = std::sqrt((1 - gamma2) / gamma2);  // |H|^2/(|H|^2 + s^2) = 0.8
  const int nd = 32, trials = 4000;
  double s_mag = 0, s_ph = 0;
  for (int k = 0; k < trials; ++k) {
    std::complex<double> gxy = 0;
    double gxx = 0;
    for (int b = 0; b < nd; ++b) {
      const std::complex<double> x(g(rng), g(rng));
      const std::complex<double> y = h * x + noise * std::complex<double>(g(rng), g(rng));
      gxy += std::conj(x) * y;
      gxx += std::norm(x);
    }
    const std::complex<double> h1 = gxy / gxx;
    s_mag += std::pow(std::abs(h1) - 1, 2);
    s_ph += std::pow(std::arg(h1 / h), 2);
  }
  const double predicted = H1Sigma(gamma2, nd).relative;
  EXPECT_NEAR(std::sqrt(s_mag / trials) / predicted, 1.0, 0.1);
  EXPECT_NEAR(std::sqrt(s_ph / trials) / predicted, 1.0, 0.1);
}

TEST(Compare, ModelAgainstItsOwnDataHasZeroResiduals) {
  const calibration::Problem p(Config(), Model(), Dataset(kSpeeds, [](double) { return kK; }));
  const Comparison c = Compare(p, Initial(p));
  ASSERT_EQ(c.points.size(), 4u);
  EXPECT_TRUE(c.has_coherence);
  EXPECT_EQ(c.averages, 3);
  const double sigma = H1Sigma(0.9999, 3).db;  // 0.035 dB
  for (const auto& pt : c.points) {
    ASSERT_EQ(pt.tones.size(), 251u);
    for (const auto& t : pt.tones) {
      EXPECT_NEAR(t.residual_db, 0, 1e-9);
      ASSERT_TRUE(t.residual_phase_deg);
      EXPECT_NEAR(*t.residual_phase_deg, 0, 1e-9);
      ASSERT_TRUE(t.sigma_db);
      EXPECT_NEAR(*t.sigma_db, sigma, 1e-12);
      EXPECT_NEAR(*t.residual_sigmas, 0, 1e-8);
    }
    EXPECT_NEAR(pt.rms_db, 0, 1e-9);
    ASSERT_TRUE(pt.fn_Hz.error && pt.zeta.error && pt.peak_db.error);
    EXPECT_NEAR(*pt.fn_Hz.test, 21.7, 0.2);
    EXPECT_NEAR(*pt.fn_Hz.error, 0, 1e-9);
    EXPECT_NEAR(*pt.zeta.error, 0, 1e-9);
    EXPECT_NEAR(*pt.peak_db.error, 0, 1e-9);
    EXPECT_TRUE(*pt.fn_pass && *pt.zeta_pass);
    // standard errors from the tones' sigmas (0.4 % per tone): small but there
    ASSERT_TRUE(pt.fn_Hz.test_std_error && pt.zeta.test_std_error && pt.peak_db.test_std_error);
    EXPECT_GT(*pt.fn_Hz.test_std_error, 0);
    EXPECT_LT(*pt.fn_Hz.test_std_error, 0.1);  // measured 0.058-0.067 Hz
    EXPECT_LT(*pt.zeta.error_std_error, 2.0);
    EXPECT_LT(*pt.peak_db.test_std_error, 0.05);
  }
  for (const auto& t : c.trends) EXPECT_EQ(t.classification, "constant") << t.sentence;
  EXPECT_TRUE(c.flags.empty()) << c.flags.front().sentence;
}

// Where the noise is small against the curvature of |H| between tones the features move
// linearly with it: tone sigmas 10x smaller (1 - gamma^2 100x smaller) give 10x smaller
// standard errors (the bootstrap draws the same normals for both).
TEST(Compare, FeatureStdErrorsScaleWithTheToneSigmas) {
  const auto se = [](double gamma2) {
    const calibration::Problem p(Config(), Model(), Dataset({1000}, [](double) { return kK; }, gamma2));
    return Compare(p, Initial(p)).points[0];
  };
  const PointComparison a = se(1 - 1e-6), b = se(1 - 1e-8);
  EXPECT_NEAR(*a.fn_Hz.test_std_error / *b.fn_Hz.test_std_error, 10, 0.5);
  EXPECT_NEAR(*a.zeta.test_std_error / *b.zeta.test_std_error, 10, 0.5);
  EXPECT_NEAR(*a.peak_db.test_std_error / *b.peak_db.test_std_error, 10, 0.5);
  // and the peak level's is of the order of one tone's sigma (several tones carry the peak)
  EXPECT_LT(*a.peak_db.test_std_error, H1Sigma(1 - 1e-6, 3).db);
  EXPECT_GT(*a.peak_db.test_std_error, 0.1 * H1Sigma(1 - 1e-6, 3).db);
}

TEST(Compare, StiffnessErrorShiftsFnBySquareRootAndTheTrendIsConstant) {
  const calibration::Problem p(Config(), Model(), Dataset(kSpeeds, [](double) { return kK; }));
  std::vector<double> full = Initial(p);
  const double x = 0.04;
  full[static_cast<size_t>(*p.model().parameters.Find("shaft.stiffness"))] *= 1 + x;
  const Comparison c = Compare(p, full);
  for (const auto& pt : c.points) {
    EXPECT_NEAR(*pt.fn_Hz.error, 100 * (std::sqrt(1 + x) - 1), 0.02) << pt.id;  // +1.98 %
    EXPECT_NEAR(*pt.zeta.error, 100 * (1 / std::sqrt(1 + x) - 1), 0.2) << pt.id;  // -1.94 %
    EXPECT_GT(pt.rms_db, 0.1);
  }
  const Trend& fn = TrendOf(c, "fn_error_pct");
  EXPECT_EQ(fn.classification, "constant") << fn.sentence;
  EXPECT_NEAR(fn.slope, 0, 1e-6);
  EXPECT_NEAR(fn.intercept, 1.98, 0.02);
  // 1242.8 Nm/rad is 4.8 prior sigmas from 1195 +- 10 Nm/rad
  ASSERT_FALSE(c.flags.empty());
  EXPECT_EQ(c.flags[0].kind, "far_from_prior");
  EXPECT_EQ(c.flags[0].parameter, "shaft.stiffness");
  EXPECT_THAT(c.flags[0].sentence, HasSubstr("4.8 prior sigmas"));
  // the worst regions lie around the shifted resonance
  ASSERT_EQ(c.worst_regions.size(), 3u);
  EXPECT_LT(c.worst_regions[0].f_lo_Hz, 23);
  EXPECT_GT(c.worst_regions[0].f_hi_Hz, 20);
}

// objective.track: a second resonance tracked beside the fitted one. A free-free chain
// J1 -k1- J2 -k2- J3 (light damping) read by the torque in k2 has two modes, the roots of
//   w^4 - w^2 (k1 (1/J1 + 1/J2) + k2 (1/J2 + 1/J3)) + k1 k2 (J1 + J2 + J3) / (J1 J2 J3) = 0;
// with the fitted mode in [10, 30] Hz and `second` tracked in [40, 90] Hz, each point's tracked
// fn is the upper root (within 0.3 %: zeta 0.01-0.02 moves the half-power peak by O(zeta^2) and
// the spline on 0.25 Hz tones), zero error against its own data; k2 +4 % in the model moves that
// mode's fn by a constant error, a trend named after the mode.
TEST(Compare, ATrackedSecondModeHasItsFeaturesAndTrends) {
  constexpr const char* kChain = R"(model: chain_3
nodes:
  J1: {inertia: 0.05 kg m^2}
  J2: {inertia: 0.02 kg m^2}
  J3: {inertia: 0.5 kg m^2}
elements:
  k1: {type: spring_damper, between: [J1, J2], stiffness: 1500 Nm/rad, damping: 0.1 Nm s/rad}
  k2: {type: spring_damper, between: [J2, J3], stiffness: 3000 Nm/rad, damping: 0.1 Nm s/rad}
excitation: {node: J1}
sensors:
  T_out: {torque_of: k2}
ttfrf: {output: T_out}
)";
  const models::Model m = models::LoadModelFromString(kChain, "chain_3.yaml");
  data::Dataset ds = calibration::testing::PerfectDataset(m, kSpeeds, Tones(5, 100, 0.25));
  for (auto& pt : ds.points) pt.coherence.assign(pt.frequency_Hz.size(), 0.9999);  // sigmas for the bootstrap
  const auto cfg = calibration::ParseCalibConfig(
      "model: chain_3.yaml\ndataset: synthetic.h5\nbands: [5, 100]\n"
      "parameters:\n  - {path: k2.stiffness, lower: 1000 Nm/rad, upper: 9000 Nm/rad}\n"
      "objective: {magnitude_db: 1, mode_band: [10, 30], track: {second: {band: [40, 90], gate: 0.1}}}\n",
      "calib.yaml", "");
  ASSERT_EQ(cfg.objective.track.size(), 1u);
  EXPECT_EQ(cfg.objective.track[0].gate, 0.1);
  const double J1 = 0.05, J2 = 0.02, J3 = 0.5, k1 = 1500, k2 = 3000;
  const double b = k1 * (1 / J1 + 1 / J2) + k2 * (1 / J2 + 1 / J3), c0 = k1 * k2 * (J1 + J2 + J3) / (J1 * J2 * J3);
  const double f_lo = std::sqrt((b - std::sqrt(b * b - 4 * c0)) / 2) / (2 * M_PI);  // 23.3 Hz
  const double f_hi = std::sqrt((b + std::sqrt(b * b - 4 * c0)) / 2) / (2 * M_PI);  // 77.9 Hz
  const calibration::Problem p(cfg, m, ds);
  const Comparison own = Compare(p, Initial(p));
  for (const auto& pt : own.points) {
    SCOPED_TRACE(pt.id);
    EXPECT_NEAR(*pt.fn_Hz.test / f_lo, 1.0, 3e-3);
    ASSERT_EQ(pt.modes.size(), 1u);
    const auto& second = pt.modes[0];
    EXPECT_EQ(second.name, "second");
    ASSERT_TRUE(second.band && second.fn_Hz.test && second.fn_Hz.error && second.zeta.error && second.peak_db.error);
    EXPECT_NEAR(*second.fn_Hz.test / f_hi, 1.0, 3e-3);
    EXPECT_NEAR(*second.fn_Hz.error, 0, 1e-9);
    EXPECT_NEAR(*second.zeta.error, 0, 1e-9);
    EXPECT_NEAR(*second.peak_db.error, 0, 1e-9);
    EXPECT_TRUE(second.fn_Hz.test_std_error && second.zeta.test_std_error);  // bootstrapped like the others
  }
  std::vector<double> full = Initial(p);
  full[static_cast<size_t>(*p.model().parameters.Find("k2.stiffness"))] *= 1.04;
  const Comparison off = Compare(p, full);
  const double b2 = k1 * (1 / J1 + 1 / J2) + 1.04 * k2 * (1 / J2 + 1 / J3), c2 = 1.04 * c0;
  const double f_hi2 = std::sqrt((b2 + std::sqrt(b2 * b2 - 4 * c2)) / 2) / (2 * M_PI);
  for (const auto& pt : off.points) EXPECT_NEAR(*pt.modes[0].fn_Hz.error, 100 * (f_hi2 / f_hi - 1), 0.05) << pt.id;
  const Trend& t = TrendOf(off, "second.fn_error_pct");
  EXPECT_EQ(t.classification, "constant") << t.sentence;
  EXPECT_THAT(t.sentence, HasSubstr("second fn error"));
  // a mode that moves with speed (k2 rising 12 % per 500 rpm: fn +4.6 .. +5.6 % a step) is
  // followed within its gate (0.1) and lost beyond a tighter one (0.02): no band, no features
  const auto upper_root = [&](double kk2) {
    const double bb = k1 * (1 / J1 + 1 / J2) + kk2 * (1 / J2 + 1 / J3), cc = k1 * kk2 * (J1 + J2 + J3) / (J1 * J2 * J3);
    return std::sqrt((bb + std::sqrt(bb * bb - 4 * cc)) / 2) / (2 * M_PI);
  };
  const auto k2_at = [&](double rpm) { return k2 * (1 + 0.12 * (rpm / 500 - 1)); };
  data::Dataset moving;
  for (double rpm : kSpeeds) {
    models::Model ms = m;
    ms.parameters.Set("k2.stiffness", k2_at(rpm));
    auto one = calibration::testing::PerfectDataset(ms, {rpm}, Tones(5, 100, 0.25));
    moving.points.push_back(one.points[0]);
  }
  for (const double gate : {0.1, 0.02}) {
    auto gc = cfg;
    gc.objective.track[0].gate = gate;
    const calibration::Problem mp(gc, m, moving);
    const Comparison mc = Compare(mp, Initial(mp));
    for (size_t i = 0; i < mc.points.size(); ++i) {
      SCOPED_TRACE(fmt::format("gate {} at {}", gate, mc.points[i].id));
      const auto& tm = mc.points[i].modes[0];
      if (gate == 0.1 || i == 0) {
        ASSERT_TRUE(tm.band && tm.fn_Hz.test);
        EXPECT_NEAR(*tm.fn_Hz.test / upper_root(k2_at(kSpeeds[i])), 1.0, 3e-3);
      } else {
        EXPECT_FALSE(tm.band);
        EXPECT_FALSE(tm.fn_Hz.test);
      }
    }
  }
  const auto j = nlohmann::json::parse(CompareJson(off));
  EXPECT_EQ(j["track_Hz"]["second"][0].get<double>(), 40.0);
  const auto& jm = j["points"][0]["tracked_modes"][0];
  EXPECT_EQ(jm["name"], "second");
  EXPECT_EQ(jm["fn"]["error"].get<double>(), *off.points[0].modes[0].fn_Hz.error);
  EXPECT_EQ(jm["zeta"]["test"].get<double>(), *off.points[0].modes[0].zeta.test);
  EXPECT_THAT(FormatCompareSummary(off), HasSubstr("tracked mode second (40-90 Hz)"));
  // a tracked band outside the CALIB's bands has no tone to track on
  auto bad = cfg;
  bad.objective.track[0].band = {120, 150};
  try {
    const calibration::Problem q(bad, m, ds);
    ADD_FAILURE() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(std::string(e.what()), HasSubstr("objective.track.second: [120, 150] Hz lies outside the CALIB's bands"));
  }
}

TEST(Compare, StiffnessFallingWithSpeedGivesARisingFnTrendOfTheRightSlope) {
  const double b = 0.02 / 1000;  // fn_model/fn_test = 1 + b n: +2 % per 1000 rpm
  const calibration::Problem p(Config(), Model(),
                               Dataset(kSpeeds, [b](double s) { return kK / ((1 + b * s) * (1 + b * s)); }));
  const Comparison c = Compare(p, Initial(p));
  // (zeta changes with K too and moves the half-power peak by O(zeta^2): +0.027 % at 2000 rpm)
  for (const auto& pt : c.points) EXPECT_NEAR(*pt.fn_Hz.error, 100 * b * pt.speed_rpm, 0.05) << pt.id;
  const Trend& fn = TrendOf(c, "fn_error_pct");
  EXPECT_EQ(fn.classification, "rising") << fn.sentence;
  EXPECT_NEAR(fn.slope, 2.0, 0.03);
  EXPECT_GT(*fn.t, 2);
  EXPECT_THAT(fn.sentence, HasSubstr("fn error +1.0 % at 500 rpm → +4.0 % at 2000 rpm, rising"));
  // zeta_test = zeta (1 + b n): the model's zeta error falls
  EXPECT_EQ(TrendOf(c, "zeta_error_pct").classification, "falling");
}

// Over SR the slope is per 0.1 SR: errors 1, 2, 3 % at SR 0.2, 0.4, 0.6 rise 0.5 % per 0.1 SR.
TEST(CompareTrend, OverSpeedRatioTheSlopeIsPerTenthOfSr) {
  const Trend t = FitTrend("cutoff_error_pct", "%", {0.2, 0.4, 0.6}, {1, 2, 3}, {}, TrendAxis::SpeedRatio);
  EXPECT_EQ(t.axis, "speed_ratio");
  EXPECT_NEAR(t.slope, 0.5, 1e-12);
  EXPECT_NEAR(t.intercept, 0.0, 1e-12);
  EXPECT_EQ(t.classification, "rising");
  EXPECT_THAT(t.sentence, ::testing::HasSubstr("cut-off error +1.0 % at SR 0.20 → +3.0 % at SR 0.60, rising"));
  EXPECT_THAT(t.sentence, ::testing::HasSubstr("%/0.1 SR"));
}

TEST(CompareTrend, RuleNeedsThreePointsAndATAboveTwo) {
  Trend t = FitTrend("fn_error_pct", "%", {750, 2000}, {0.5, 7});
  EXPECT_EQ(t.classification, "constant");
  EXPECT_FALSE(t.slope_std_error);
  EXPECT_NEAR(t.slope, 5.2, 1e-12);
  // 0.5 + 4 %/1000 rpm with one value off the line by 0.1
  t = FitTrend("fn_error_pct", "%", {750, 1250, 1500, 2400}, {0.5, 2.6, 3.5, 7.1});
  EXPECT_EQ(t.classification, "rising");
  EXPECT_NEAR(t.slope, 4, 0.1);
  EXPECT_THAT(t.sentence, HasSubstr("fn error +0.5 % at 750 rpm → +7.1 % at 2400 rpm, rising"));
  // the same line, but the values are known to +-5 %: not significant
  t = FitTrend("fn_error_pct", "%", {750, 1250, 1500, 2400}, {0.5, 2.6, 3.5, 7.1}, {5.0, 5.0, 5.0, 5.0});
  EXPECT_EQ(t.classification, "constant");
  EXPECT_LT(std::abs(*t.t), 2);
  // scatter: OLS std error s/sqrt(Sxx) with s^2 = RSS/(n-2); y = 1, 3, 2 at x = 1, 2, 3 (1000 rpm)
  t = FitTrend("rms_db", "dB", {1000, 2000, 3000}, {1, 3, 2});
  EXPECT_NEAR(t.slope, 0.5, 1e-12);
  EXPECT_NEAR(*t.slope_std_error, std::sqrt(1.5 / 1 / 2), 1e-12);
  EXPECT_EQ(t.classification, "constant");
  t = FitTrend("zeta_error_pct", "%", {1000, 2000, 3000}, {-1, -5, -9.1});
  EXPECT_EQ(t.classification, "falling");
}

TEST(CompareFlags, ImbalanceLineLowCoherenceAndModeAtBandEdge) {
  data::Dataset ds = Dataset({1200}, [](double) { return kK; });
  auto& pt = ds.points[0];
  for (size_t i = 0; i < pt.frequency_Hz.size(); ++i) {
    if (std::abs(pt.frequency_Hz[i] - 20.0) < 1e-6) pt.coherence[i] = 0.5;  // 1st order of 1200 rpm
    if (std::abs(pt.frequency_Hz[i] - 30.0) < 1e-6) pt.coherence[i] = 0.6;
  }
  const calibration::CalibConfig cfg = calibration::ParseCalibConfig(
      "model: m.yaml\ndataset: d.h5\nbands: [10, 35]\nparameters: [{path: shaft.damping, lower: 0.1 Nm s/rad, upper: 10 Nm s/rad}]\n"
      "objective: {magnitude_db: 1, mode_band: [15, 22.5]}\n",
      "calib.yaml", "");
  const calibration::Problem p(cfg, Model(), ds);
  CompareOptions o;
  o.bin_Hz = 0.1;
  const Comparison c = Compare(p, Initial(p), o);
  ASSERT_EQ(c.points.size(), 1u);
  EXPECT_EQ(c.points[0].low_coherence_tones, 2);
  std::vector<std::string> kinds;
  for (const auto& f : c.flags) kinds.push_back(f.kind);
  std::sort(kinds.begin(), kinds.end());
  EXPECT_EQ(kinds, (std::vector<std::string>{"imbalance_line", "low_coherence", "mode_at_band_edge", "mode_at_band_edge"}));
  for (const auto& f : c.flags) {
    if (f.kind == "imbalance_line") {
      EXPECT_NEAR(*f.frequency_Hz, 20.0, 1e-9);
      EXPECT_THAT(f.sentence, HasSubstr("1st engine order 20 Hz"));
    }
    if (f.kind == "mode_at_band_edge") {
      EXPECT_THAT(f.sentence, HasSubstr("22.5 Hz (mode_band)"));
    }
  }
  // 30 Hz is not an engine order of 1200 rpm (20, 40 Hz): low coherence only
  for (const auto& t : c.points[0].tones) {
    if (std::abs(t.frequency_Hz - 30.0) < 1e-6) {
      EXPECT_EQ(t.engine_order, 0);
    }
    if (std::abs(t.frequency_Hz - 20.05) < 0.06) {
      EXPECT_EQ(t.engine_order, 1);
    }
  }
}

TEST(CompareFlags, ValueFarFromItsStatedInitialWithoutPrior) {
  const calibration::Problem p(Config(), Model(), Dataset(kSpeeds, [](double) { return kK; }));
  std::vector<double> full = Initial(p);
  full[static_cast<size_t>(*p.model().parameters.Find("shaft.damping"))] = 6;  // 6 x the initial 1 Nm s/rad
  const Comparison c = Compare(p, full);
  ASSERT_EQ(c.flags.size(), 1u);
  EXPECT_EQ(c.flags[0].kind, "far_from_initial");
  EXPECT_EQ(c.flags[0].sentence,
            "shaft.damping = 6 Nm s/rad is 6 x its stated initial 1 Nm s/rad (beyond a factor 5): check the value, or another "
            "effect is absorbed here");
}

// A point where one side has a cut-off and the other none is flagged, with the other side's
// value and why. The shaft damped to zeta 1 is a low-pass, |H| = r sqrt(1 + 4 x^2) / (1 + x^2)
// (x = f / 21.8 Hz), crossing the level near x^2 = 3 + sqrt(8) (52.6 Hz against r / sqrt(2)); the
// "measured" |H| sinks to a plateau 3.2 dB below r and never reaches the level: no cut-off.
TEST(Compare, AMissingCutoffOnOneSideIsFlagged) {
  models::Model m = Model();
  const double jr = 0.067 * 1.34 / (0.067 + 1.34), r = 1.34 / (0.067 + 1.34);
  m.parameters.Set("shaft.damping", 2 * std::sqrt(kK * jr));  // zeta 1
  data::Dataset ds = calibration::testing::PerfectDataset(m, {1000}, Tones(1, 120, 1));
  auto& pt = ds.points[0];
  pt.clutch = "open";
  pt.coherence.assign(pt.frequency_Hz.size(), 0.9999);
  for (size_t i = 0; i < pt.frequency_Hz.size(); ++i) pt.ttfrf[i] = r * std::pow(10.0, -3.2 * (1 - std::exp(-pt.frequency_Hz[i] / 10)) / 20);
  const auto cfg = calibration::ParseCalibConfig(
      "model: shaft_2dof.yaml\ndataset: synthetic.h5\nbands: [1, 120]\n"
      "parameters:\n  - {path: shaft.stiffness, lower: 500 Nm/rad, upper: 3000 Nm/rad}\n"
      "objective: {magnitude_db: 1, lowpass_gain_below: 3 Hz}\n",
      "calib.yaml", "");
  const calibration::Problem p(cfg, m, ds);
  const Comparison c = Compare(p, Initial(p));
  ASSERT_EQ(c.points.size(), 1u);
  const auto& cut = c.points[0].cutoff_Hz;
  EXPECT_FALSE(cut.test);
  ASSERT_TRUE(cut.model);
  // the 0 Hz gain is extrapolated from the 1-3 Hz tones (1/|H|^2 a line in f^2, ComputeCutoff), so
  // the level is that gain over sqrt(2); the crossing of the closed form by bisection
  const double fn = std::sqrt(kK / jr) / (2 * M_PI);
  const auto h = [&](double f) {
    const double x = f / fn;
    return r * std::sqrt(1 + 4 * x * x) / (1 + x * x);
  };
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (double f : {1.0, 2.0, 3.0}) {
    const double x = f * f, y = 1 / (h(f) * h(f));
    sx += x, sy += y, sxx += x * x, sxy += x * y;
  }
  const double g1 = (3 * sxy - sx * sy) / (3 * sxx - sx * sx), g0 = (sy - g1 * sx) / 3;
  const double level = 1 / std::sqrt(g0) / std::sqrt(2.0);
  double lo = 30, hi = 100;  // above the zeta-1 bump at fn
  for (int i = 0; i < 60; ++i) (h(0.5 * (lo + hi)) > level ? lo : hi) = 0.5 * (lo + hi);
  EXPECT_NEAR(*cut.model / lo, 1.0, 2e-3);  // natural spline on 1 Hz tones
  EXPECT_FALSE(cut.error);
  int flagged = 0;
  for (const auto& f : c.flags) {
    if (f.kind != "cutoff_unavailable") continue;
    ++flagged;
    EXPECT_THAT(f.sentence, HasSubstr(fmt::format("no cut-off in the test (the model's: {:.3g} Hz)", *cut.model)));
    EXPECT_THAT(f.sentence, HasSubstr("ComputeCutoff: |H| stays above gain/sqrt(2)")) << f.sentence;  // the why
  }
  EXPECT_EQ(flagged, 1);
}

TEST(Compare, WithoutCoherenceThereAreNoSigmas) {
  const calibration::Problem p(Config(), Model(), Dataset(kSpeeds, [](double) { return kK; }, -1));
  const Comparison c = Compare(p, Initial(p));
  EXPECT_FALSE(c.has_coherence);
  EXPECT_FALSE(c.rms_sigmas);
  for (const auto& t : c.points[0].tones) EXPECT_FALSE(t.sigma_db || t.residual_sigmas || t.coherence);
  EXPECT_FALSE(c.points[0].fn_Hz.test_std_error);
  const auto j = nlohmann::json::parse(CompareJson(c));
  EXPECT_TRUE(j["points"][0]["tones"][0]["sigma_db"].is_null());
  EXPECT_THAT(FormatCompareSummary(c), HasSubstr("sigmas: none (the dataset has no coherence)"));
}

// ---- compare.json reads back to the in-memory numbers, for every shipped CALIB

void ExpectNum(const nlohmann::json& j, const std::optional<double>& v, const std::string& where) {
  if (v && std::isfinite(*v)) {
    ASSERT_TRUE(j.is_number()) << where;
    EXPECT_EQ(j.get<double>(), *v) << where;
  } else {
    EXPECT_TRUE(j.is_null()) << where;
  }
}

void ExpectFeature(const nlohmann::json& j, const Feature& f, const std::string& where) {
  ExpectNum(j["test"], f.test, where + ".test");
  ExpectNum(j["model"], f.model, where + ".model");
  ExpectNum(j["error"], f.error, where + ".error");
  ExpectNum(j["test_std_error"], f.test_std_error, where + ".test_std_error");
  ExpectNum(j["error_std_error"], f.error_std_error, where + ".error_std_error");
}

TEST(CompareJson, RoundTripsEveryShippedCalib) {
  namespace fs = std::filesystem;
  int n = 0;
  for (const auto& dir : fs::directory_iterator(fs::path(TTFIT_SOURCE_DIR) / "configs/campaigns")) {
    for (const char* name : {"calibrate.yaml", "calibrate_effects.yaml"}) {
      const fs::path path = dir.path() / name;
      if (!fs::exists(path)) continue;
      SCOPED_TRACE(path.string());
      ++n;
      const calibration::CalibConfig cfg = calibration::LoadCalibConfig(path.string());
      if (!cfg.builds.empty()) {  // a joint calibration: each build's compare.json, joint_calibration_test.cpp
        --n;
        continue;
      }
      const calibration::Problem p(cfg, models::LoadModel(cfg.model_path), data::ReadDataset(cfg.dataset_path));
      const Comparison c = Compare(p, Initial(p), CompareOptionsFor(cfg));
      EXPECT_EQ(c.averages, 3);  // every shipped plan: records of three half-overlapping blocks
      const auto j = nlohmann::json::parse(CompareJson(c));
      EXPECT_EQ(j["format"], "ttfit-compare");
      EXPECT_EQ(j["sigma"]["n_d"].get<int>(), c.averages);
      ExpectNum(j["rms_db"], c.rms_db, "rms_db");
      ExpectNum(j["rms_sigmas"], c.rms_sigmas, "rms_sigmas");
      ASSERT_EQ(j["points"].size(), c.points.size());
      size_t rows = 0;
      for (size_t i = 0; i < c.points.size(); ++i) {
        const auto& jp = j["points"][i];
        const auto& pc = c.points[i];
        EXPECT_EQ(jp["point"].get<std::string>(), pc.id);
        EXPECT_EQ(jp["speed_rpm"].get<double>(), pc.speed_rpm);
        ExpectNum(jp["rms_db"], pc.rms_db, pc.id + ".rms_db");
        ExpectNum(jp["rms_sigmas"], pc.rms_sigmas, pc.id + ".rms_sigmas");
        EXPECT_EQ(jp["low_coherence_tones"].get<int>(), pc.low_coherence_tones);
        ExpectFeature(jp["fn"], pc.fn_Hz, pc.id + ".fn");
        ExpectFeature(jp["zeta"], pc.zeta, pc.id + ".zeta");
        ExpectFeature(jp["peak"], pc.peak_db, pc.id + ".peak");
        if (c.antiresonance_band) {
          ExpectFeature(jp["antiresonance_order"], pc.ar_order, pc.id + ".antiresonance_order");
          ExpectFeature(jp["antiresonance_depth"], pc.ar_depth_db, pc.id + ".antiresonance_depth");
          ExpectFeature(jp["antiresonance_zeta"], pc.ar_zeta, pc.id + ".antiresonance_zeta");
          ASSERT_EQ(jp["cpa_damping"].size(), pc.cpa_damping.size()) << pc.id;
          for (size_t k = 0; k < pc.cpa_damping.size(); ++k) {
            const auto& je = jp["cpa_damping"][k];
            const auto& e = pc.cpa_damping[k];
            const std::string w = pc.id + ".cpa_damping." + e.element;
            EXPECT_EQ(je["element"].get<std::string>(), e.element);
            ExpectNum(je["host_speed_rpm"], e.host_speed_rpm, w);
            ExpectNum(je["model_damping"], e.model_damping, w);
            ExpectNum(je["test_order"], e.test.order, w);
            ExpectNum(je["test_zeta"], e.test.zeta, w);
            ExpectNum(je["test_zeta_std_error"], e.test.zeta_std_error, w);
            ExpectNum(je["model_order"], e.model.order, w);
            ExpectNum(je["model_zeta"], e.model.zeta, w);
            ExpectNum(je["eq57_test"], e.eq57_test, w);
            ExpectNum(je["eq57_test_std_error"], e.eq57_test_std_error, w);
            ExpectNum(je["eq57_model"], e.eq57_model, w);
            ExpectNum(je["bias_pct"], e.bias_pct, w);
            ExpectNum(je["eq57_corrected"], e.eq57_corrected, w);
            ExpectNum(je["disagreement_pct"], e.disagreement_pct, w);
            ASSERT_EQ(je["near_modes_Hz"].size(), e.near_modes_Hz.size()) << w;
            for (size_t m = 0; m < e.near_modes_Hz.size(); ++m) ExpectNum(je["near_modes_Hz"][m], e.near_modes_Hz[m], w);
            EXPECT_EQ(je["single_dof"].get<bool>(), e.single_dof) << w;
            EXPECT_EQ(je["sentence"].get<std::string>(), e.sentence) << w;
            ExpectNum(je["max_swing_order_model"], e.max_swing_order_model, w);
            ExpectNum(je["phase_extremum_order_model"], e.phase_extremum_order_model, w);
            ExpectNum(je["phase_extremum_order_test"], e.phase_extremum_order_test, w);
          }
        }
        if (c.lowpass_gain_below_Hz) {
          ExpectFeature(jp["cutoff"], pc.cutoff_Hz, pc.id + ".cutoff");
          ExpectFeature(jp["low_frequency_gain"], pc.lf_gain_db, pc.id + ".low_frequency_gain");
        }
        EXPECT_EQ(jp.contains("speed_ratio"), pc.speed_ratio.test || pc.speed_ratio.model) << pc.id;
        if (jp.contains("speed_ratio")) ExpectFeature(jp["speed_ratio"], pc.speed_ratio, pc.id + ".speed_ratio");
        EXPECT_EQ(jp["fn_pass"].is_null(), !pc.fn_pass);
        if (pc.fn_pass) {
          EXPECT_EQ(jp["fn_pass"].get<bool>(), *pc.fn_pass);
        }
        ASSERT_EQ(jp["tones"].size(), pc.tones.size());
        rows += pc.tones.size();
        for (size_t k = 0; k < pc.tones.size(); ++k) {
          const auto& jt = jp["tones"][k];
          const auto& t = pc.tones[k];
          const std::string w = fmt::format("{}@{}", pc.id, t.frequency_Hz);
          EXPECT_EQ(jt["frequency_Hz"].get<double>(), t.frequency_Hz) << w;
          ExpectNum(jt["measured_db"], t.measured_db, w);
          ExpectNum(jt["model_db"], t.model_db, w);
          ExpectNum(jt["residual_db"], t.residual_db, w);
          ExpectNum(jt["sigma_db"], t.sigma_db, w);
          ExpectNum(jt["residual_sigmas"], t.residual_sigmas, w);
          ExpectNum(jt["residual_phase_deg"], t.residual_phase_deg, w);
          ExpectNum(jt["sigma_phase_deg"], t.sigma_phase_deg, w);
          ExpectNum(jt["phase_residual_sigmas"], t.phase_residual_sigmas, w);
          ExpectNum(jt["coherence"], t.coherence, w);
          EXPECT_EQ(jt["engine_order"].get<int>(), t.engine_order) << w;
          EXPECT_EQ(jt["low_coherence"].get<bool>(), t.low_coherence) << w;
        }
      }
      ASSERT_EQ(j["trends"].size(), c.trends.size());
      for (size_t i = 0; i < c.trends.size(); ++i) {
        const auto& jt = j["trends"][i];
        EXPECT_EQ(jt["feature"].get<std::string>(), c.trends[i].feature);
        ExpectNum(jt["slope_per_1000rpm"], c.trends[i].slope, c.trends[i].feature);
        ExpectNum(jt["slope_std_error_per_1000rpm"], c.trends[i].slope_std_error, c.trends[i].feature);
        ExpectNum(jt["t"], c.trends[i].t, c.trends[i].feature);
        ExpectNum(jt["intercept"], c.trends[i].intercept, c.trends[i].feature);
        EXPECT_EQ(jt["classification"].get<std::string>(), c.trends[i].classification);
      }
      ASSERT_EQ(j["flags"].size(), c.flags.size());
      for (size_t i = 0; i < c.flags.size(); ++i) EXPECT_EQ(j["flags"][i]["sentence"].get<std::string>(), c.flags[i].sentence);
      ASSERT_EQ(j["worst_regions"].size(), c.worst_regions.size());
      for (size_t i = 0; i < c.worst_regions.size(); ++i) {
        ExpectNum(j["worst_regions"][i]["score"], c.worst_regions[i].score, "score");
        ExpectNum(j["worst_regions"][i]["mean_residual_db"], c.worst_regions[i].mean_residual_db, "mean");
      }
      ASSERT_EQ(j["parameters"].size(), c.parameters.size());
      for (size_t i = 0; i < c.parameters.size(); ++i) {
        ExpectNum(j["parameters"][i]["value_si"], c.parameters[i].value_si, c.parameters[i].name);
      }
      // residuals.csv: a header and one row per tone
      const std::string csv = ResidualsCsv(c);
      EXPECT_EQ(static_cast<size_t>(std::count(csv.begin(), csv.end(), '\n')), rows + 1);
    }
  }
  EXPECT_EQ(n, 21);  // 14 campaigns, 7 of them with an effects CALIB
}

// The open converter A against its own virtual test (the truth model, which hides the flow
// inertia): the model's steady-state SR is the SR the plan's speeds were chosen for (the point
// labels, 2 decimals) and, within the rectification of the converter's quadratic law, the SR
// the virtual test measured from the mean speeds; the cut-off and the 0 Hz gain of model and
// data agree, and the cut-off rises with SR.
TEST(Compare, OpenConverterSpeedRatioCutoffAndGainAgainstItsOwnVirtualTest) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::path(TTFIT_SOURCE_DIR) / "configs/campaigns/open_tc_a";
  calibration::CalibConfig cfg = calibration::LoadCalibConfig((dir / "calibrate.yaml").string());
  ASSERT_TRUE(cfg.objective.lowpass_gain_below_Hz);
  cfg.model_path = (dir / "truth.yaml").string();
  const calibration::Problem p(cfg, models::LoadModel(cfg.model_path), data::ReadDataset(cfg.dataset_path));
  const Comparison c = Compare(p, Initial(p), CompareOptionsFor(cfg));
  ASSERT_EQ(c.points.size(), 7u);
  double last_cutoff = 0;
  // trends over SR as well as over speed: the same features, the same classification (SR rises
  // with the output speed at a fixed torque), the SR range of the plan
  ASSERT_EQ(c.sr_trends.size(), c.trends.size());
  for (size_t i = 0; i < c.trends.size(); ++i) {
    EXPECT_EQ(c.sr_trends[i].feature, c.trends[i].feature);
    EXPECT_EQ(c.sr_trends[i].axis, "speed_ratio");
    EXPECT_NEAR(c.sr_trends[i].x_lo, 0.2, 0.005);
    // every point has an rms; SR 0.95 has no half-power zeta (the damper mode is gone)
    if (c.sr_trends[i].feature == "rms_db") {
      EXPECT_NEAR(c.sr_trends[i].x_hi, 0.95, 0.005);
    }
    EXPECT_THAT(c.sr_trends[i].sentence, ::testing::HasSubstr("at SR 0.20"));
  }
  const auto j = nlohmann::json::parse(CompareJson(c));
  ASSERT_EQ(j["trends_over_speed_ratio"].size(), c.sr_trends.size());
  EXPECT_EQ(j["trends_over_speed_ratio"][0]["slope_per_0.1_sr"].get<double>(), c.sr_trends[0].slope);
  for (const auto& pt : c.points) {
    SCOPED_TRACE(pt.id);
    ASSERT_TRUE(pt.speed_ratio.model && pt.speed_ratio.test && pt.speed_ratio.error);
    // the label says SR0.20 ... SR0.95
    EXPECT_NEAR(*pt.speed_ratio.model, std::stod(pt.id.substr(2)), 0.005);
    // the measured SR is the mean output over the mean input speed under 6.5 Nm tones: the pump
    // absorbs C mean(w_p^2) = C (mean(w_p)^2 + var), so its mean speed sits a little below the
    // static one and the measured SR a little above (measured -0.22 % at SR 0.2, shrinking with
    // SR); the issue's bound on a predicted SR is 1 %
    EXPECT_LT(std::abs(*pt.speed_ratio.error), 0.5);
    ASSERT_TRUE(pt.cutoff_Hz.test && pt.cutoff_Hz.model && pt.lf_gain_db.error);
    // the tri-tone virtual test against the linear model (0.16-0.53 dB rms per point): measured
    // cut-off errors within 1.03 % below SR 0.93 (-5.7 % at SR 0.93, where the tones swing the
    // converter across its coupling point and the linearisation at the mean misses: the time
    // model's is -0.1 %), 0 Hz gains within 0.05 dB
    EXPECT_LT(std::abs(*pt.cutoff_Hz.error), *pt.speed_ratio.model < 0.92 ? 1.5 : 8.0);
    EXPECT_LT(std::abs(*pt.lf_gain_db.error), 0.1);
    if (*pt.speed_ratio.model < 0.94) {
      EXPECT_GT(*pt.cutoff_Hz.test, last_cutoff);
      last_cutoff = *pt.cutoff_Hz.test;
    }
  }
}

// Open converter B against its own virtual test: at SR 0.93 the linear model's |H| touches the
// -3 dB level (0.07 dB below it at 19 Hz) and rises over the damper mode before it crosses for
// good at 33.2 Hz, where the data cross (33.4 Hz; they stay 0.24-0.4 dB above the level at
// 17-21 Hz). The touch is stepped over, so both cut-offs are the crossing after the mode
// (-1.3 %; the first crossing alone gave -48 %), and every point's cut-off agrees within 1.5 %
// with no point flagged for a missing one. Cut to 1-30 Hz, the data's crossing lies beyond the
// tones and the model's touch is all there is: neither has a cut-off, and nothing is compared.
TEST(Compare, OpenConverterTouchOfTheLevelIsSteppedOver) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::path(TTFIT_SOURCE_DIR) / "configs/campaigns/open_tc_b";
  calibration::CalibConfig cfg = calibration::LoadCalibConfig((dir / "calibrate.yaml").string());
  cfg.model_path = (dir / "truth.yaml").string();
  const auto model = models::LoadModel(cfg.model_path);
  const auto data = data::ReadDataset(cfg.dataset_path);
  const calibration::Problem p(cfg, model, data);
  const Comparison c = Compare(p, Initial(p), CompareOptionsFor(cfg));
  for (const auto& f : c.flags) EXPECT_NE(f.kind, "cutoff_unavailable") << f.sentence;
  ASSERT_EQ(c.points.size(), 6u);
  for (const auto& pt : c.points) {
    SCOPED_TRACE(pt.id);
    ASSERT_TRUE(pt.cutoff_Hz.error);
    EXPECT_LT(std::abs(*pt.cutoff_Hz.error), 1.5);
    if (pt.id == "SR0.93") {
      EXPECT_NEAR(*pt.cutoff_Hz.test, 33.4, 0.1);
      EXPECT_GT(*pt.cutoff_Hz.model, 30.0);  // after the damper mode, not the touch at 17 Hz
    }
  }
  calibration::CalibConfig cut = cfg;
  cut.bands = {{1, 30}};
  cut.objective.fn = 0;  // the damper mode sits at the band edge there
  const calibration::Problem q(cut, model, data);
  const Comparison k = Compare(q, Initial(q), CompareOptionsFor(cut));
  const auto& last = k.points.back();
  ASSERT_EQ(last.id, "SR0.93");
  EXPECT_FALSE(last.cutoff_Hz.test);
  EXPECT_FALSE(last.cutoff_Hz.model);
}

}  // namespace
}  // namespace ttfit::diagnosis
