// The tuner against closed-form answers: the classical TVA's equal-peak optimum (Den Hartog's
// fixed points and the exact minimax of Nishihara & Asami), the chapter-2 pTVA tunings against
// eq. 2.12, bounds and constraints at the optimum, and the TUNE file's one-line errors.
#include "estimation/tune/tune.hpp"
#include "models/error.hpp"
#include "models/linear.hpp"
#include "tests/reference/chapter2.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <unistd.h>

namespace ttfit::tune {
namespace {

const std::string kTune = std::string(TTFIT_SOURCE_DIR) + "/configs/tune/";
const std::string kModels = std::string(TTFIT_SOURCE_DIR) + "/configs/models/";

struct Tuned {
  std::unique_ptr<Tuner> tuner;
  TuneResult result;
};

Tuned TuneText(const std::string& text, const std::string& name = "tune.yaml") {
  models::Model m;
  TuneConfig c = ParseTuneConfig(text, name, kTune, &m);
  c.solver.progress = false;
  Tuned r;
  r.tuner = std::make_unique<Tuner>(std::move(c), std::move(m));
  r.result = RunTune(*r.tuner);
  return r;
}

Tuned TuneFile(const std::string& file) {
  models::Model m;
  TuneConfig c = LoadTuneConfig(kTune + file, &m);
  c.solver.progress = false;
  Tuned r;
  r.tuner = std::make_unique<Tuner>(std::move(c), std::move(m));
  r.result = RunTune(*r.tuner);
  return r;
}

// The interior peaks (not at a band edge) of the tuned design at point 0.
std::vector<Peak> InteriorPeaks(const TuneResult& r) {
  std::vector<Peak> v;
  for (const auto& p : r.after.points[0].peaks) {
    if (!p.at_band_edge) v.push_back(p);
  }
  return v;
}

double Mag(double db) { return std::pow(10.0, db / 20.0); }

// |x1 / x_static| of an undamped primary with a damped absorber (Den Hartog): g = w / w1,
// f = w_absorber / w1, zeta = c / (2 m_absorber w1), mu the mass ratio.
double DenHartogMagnification(double g, double f, double zeta, double mu) {
  const double a = 2 * zeta * g, b = g * g - f * f;
  const double num = a * a + b * b;
  const double d1 = a * (g * g - 1 + mu * g * g), d2 = mu * f * f * g * g - (g * g - 1) * b;
  return std::sqrt(num / (d1 * d1 + d2 * d2));
}

// tva_sdof.yaml: J1 = 1 kg m^2, k1 = 1e4 Nm/rad (w1 = 100 rad/s), J2 = 0.05 kg m^2.
constexpr double kMu = 0.05, kJ2 = 0.05, kW1 = 100;

TEST(TuneTva, EqualPeakOptimumIsDenHartogsAndTheExactMinimax) {
  const Tuned run = TuneFile("tva_den_hartog.yaml");
  const auto& r = run.result;
  ASSERT_TRUE(r.feasible);
  const double k = r.tuned_si[0], c = r.tuned_si[1];
  // Den Hartog: tuning ratio 1/(1+mu), c / (2 J2 w1) = sqrt(3 mu / (8 (1+mu)^3))
  const double k_dh = kJ2 * std::pow(kW1 / (1 + kMu), 2);
  const double c_dh = 2 * kJ2 * kW1 * std::sqrt(3 * kMu / (8 * std::pow(1 + kMu, 3)));
  EXPECT_NEAR(k / k_dh, 1, 5e-3);
  EXPECT_NEAR(c / c_dh, 1, 5e-3);
  // Nishihara & Asami (2002), the exact minimisation of the maximum magnification: tuning ratio
  // gamma and absorber damping ratio zeta_a = c / (2 J2 gamma w1). The tuner is an exact minimax,
  // so it lands on these far more closely than on the fixed-point approximation.
  const double s = std::sqrt(4 + 3 * kMu);
  const double gamma = 2 / (1 + kMu) *
                       std::sqrt(2 * (16 + 23 * kMu + 9 * kMu * kMu + 2 * (2 + kMu) * s) / (3 * (64 + 80 * kMu + 27 * kMu * kMu)));
  const double zeta_a = 0.25 * std::sqrt((8 + 9 * kMu - 4 * s) / (1 + kMu));
  const double k_exact = kJ2 * std::pow(gamma * kW1, 2), c_exact = 2 * kJ2 * gamma * kW1 * zeta_a;
  EXPECT_NEAR(k / k_exact, 1, 1e-4);
  EXPECT_NEAR(c / c_exact, 1, 5e-4);
  std::printf("TVA mu=0.05: k %.4f Nm/rad (Den Hartog %.4f, exact %.4f), c %.5f Nm s/rad (Den Hartog %.5f, exact %.5f)\n", k,
              k_dh, k_exact, c, c_dh, c_exact);
  // two equal peaks; the fixed points' height sqrt(1 + 2/mu) bounds every design's maximum from below
  const auto peaks = InteriorPeaks(r);
  ASSERT_EQ(peaks.size(), 2u);
  EXPECT_NEAR(Mag(peaks[0].db) / Mag(peaks[1].db), 1, 1e-3);
  const double h_fixed = std::sqrt(1 + 2 / kMu);
  EXPECT_GE(Mag(r.after.objective_db), h_fixed * (1 - 1e-9));
  // the largest magnification of the exact optimum from Den Hartog's closed-form response (not
  // ttfit's), on a 0.1 mHz grid: the tuned design's maximum is as low, to 1e-5
  double h_exact = 0;
  for (double g = 0.8; g < 1.2; g += 1e-6 * 2 * models::kPi / kW1 * 100) {
    h_exact = std::max(h_exact, DenHartogMagnification(g, gamma, c_exact / (2 * kJ2 * kW1), kMu));
  }
  EXPECT_NEAR(Mag(r.after.objective_db) / h_exact, 1, 1e-5);
  std::printf("largest magnification %.6f (exact optimum %.6f, fixed points %.6f)\n", Mag(r.after.objective_db), h_exact, h_fixed);
  // every start of the shipped set-up ends at the same optimum
  for (const auto& s0 : r.starts) EXPECT_NEAR(s0.objective_db, r.after.objective_db, 1e-4) << s0.origin;
}

TEST(TuneTva, CobylaAndNoGlobalSearchReachTheSameOptimum) {
  const std::string text = R"(model: ../models/tva_sdof.yaml
parameters:
  - {path: absorber.stiffness, lower: 200 Nm/rad, upper: 800 Nm/rad, scale: log}
  - {path: absorber.damping, lower: 0.2 Nm s/rad, upper: 10 Nm s/rad, scale: log}
objective: {kind: peak, band: [5 Hz, 30 Hz]}
solver: {global: none, local: cobyla, multistart: 2, max_evaluations: 2000}
)";
  const Tuned slsqp = TuneFile("tva_den_hartog.yaml");
  const Tuned cobyla = TuneText(text);
  EXPECT_NEAR(cobyla.result.tuned_si[0] / slsqp.result.tuned_si[0], 1, 1e-4);
  EXPECT_NEAR(cobyla.result.tuned_si[1] / slsqp.result.tuned_si[1], 1, 2e-3);
  EXPECT_NEAR(cobyla.result.after.objective_db, slsqp.result.after.objective_db, 1e-3);
}

// The primary mode of a pTVA model with its absorber detached (rubber of negligible stiffness):
// the 2-DOF dyno mode with the gear set, f_mode of eq. 2.12.
double PrimaryModeHz(const Tuner& t) {
  models::Model m = t.model();
  m.parameters.Set("rubber.stiffness", 1e-9);
  m.parameters.Set("rubber.damping", 0);
  const models::Assembly a(*m.network, m.parameters.values(), {});
  double f = 0;
  for (const auto& md : models::ComputeModes(models::ComputeStateSpace(a))) {
    if (md.kind == "oscillatory") f = std::max(f, md.fn_Hz);
  }
  return f;
}

TEST(TunePtva, EqualPeaksAndTheFixedPointRatioOfEq212) {
  for (const std::string name : {"ptva_sun", "ptva_ring"}) {
    const Tuned run = TuneFile(name + ".yaml");
    const auto& r = run.result;
    ASSERT_TRUE(r.feasible) << name;
    const auto peaks = InteriorPeaks(r);
    ASSERT_EQ(peaks.size(), 2u) << name;
    EXPECT_NEAR(Mag(peaks[0].db) / Mag(peaks[1].db), 1, 5e-3) << name;
    // the tuned design beats the dissertation's (the model file's values) on the same criterion
    EXPECT_LT(r.after.objective_db, r.before.objective_db - 1) << name;
    // and every start (the dissertation's design, the global search's best, a hypercube point) ends there
    for (const auto& s0 : r.starts) EXPECT_NEAR(s0.objective_db, r.after.objective_db, 1e-4) << name << " " << s0.origin;
    const double J4 = run.tuner->model().parameters.Get("J4.inertia");
    const double f_tva = std::sqrt(r.tuned_si[0] / J4) / (2 * models::kPi);
    const double f_mode = PrimaryModeHz(*run.tuner);
    const double ratio = f_tva / f_mode, ratio_212 = reference::PtvaFixedPointRatio(run.tuner->model());
    std::printf("%s: rubber %.4f Nm/rad, %.4f Nm s/rad; peaks %.4f / %.4f dB at %.3f / %.3f Hz; f_tva %.3f Hz, f_mode %.3f Hz, "
                "tuned ratio %.4f, eq. 2.12 %.4f\n",
                name.c_str(), r.tuned_si[0], r.tuned_si[1], peaks[0].db, peaks[1].db, peaks[0].frequency_Hz,
                peaks[1].frequency_Hz, f_tva, f_mode, ratio, ratio_212);
    // Eq. 2.12 is the fixed-point theory of an undamped single-DOF primary; on the 2-DOF dyno with
    // mass ratios of 0.3-1.1 the dissertation found it 15 % off its own tuning (0.466 vs 0.546
    // for the sun pTVA). The exact minimax lies as close.
    EXPECT_NEAR(ratio / ratio_212, 1, 0.2) << name;
  }
}

// The shipped sun pTVA tuning confirms itself in the virtual test: the model is linear, so the
// measured objective equals the linear one on the same tones to the lab processing's precision.
TEST(TuneConfirmation, VirtualTestOfALinearModelAgreesWithItsTtfrf) {
  const Tuned run = TuneFile("ptva_sun.yaml");
  ASSERT_TRUE(run.result.confirmation.has_value());
  const auto& c = *run.result.confirmation;
  ASSERT_EQ(c.points.size(), 1u);
  EXPECT_NEAR(c.test_initial_db, c.linear_initial_db, 1e-4);
  EXPECT_NEAR(c.test_tuned_db, c.linear_tuned_db, 1e-4);
  EXPECT_LT(c.test_tuned_db, c.test_initial_db - 3);
  // on the plan's 0.5 Hz tones the tuned peaks are seen below their refined height
  EXPECT_LE(c.linear_tuned_db, run.result.after.objective_db + 1e-9);
}

TEST(TuneConstraints, BoundsAndAnActiveRatioHoldAtTheOptimum) {
  // the ratio k_absorber / k_primary at most 0.04 (the free optimum is 0.04535)
  const std::string text = R"(model: ../models/tva_sdof.yaml
parameters:
  - {path: absorber.stiffness, lower: 200 Nm/rad, upper: 800 Nm/rad, scale: log}
  - {path: absorber.damping, lower: 0.2 Nm s/rad, upper: 1.1 Nm s/rad, initial: 1 Nm s/rad}
objective: {kind: peak, band: [5 Hz, 30 Hz]}
constraints:
  - {ratio: [absorber.stiffness, primary.stiffness], max: 0.04}
)";
  const Tuned run = TuneText(text);
  const auto& r = run.result;
  EXPECT_TRUE(r.feasible);
  EXPECT_LE(r.tuned_si[0] / 1e4, 0.04 * (1 + 1e-6));
  EXPECT_NEAR(r.tuned_si[0] / 1e4, 0.04, 1e-5);  // active
  EXPECT_NEAR(r.tuned_si[1], 1.1, 1e-6);  // damping at its upper bound (the free optimum is 1.276)
  EXPECT_LE(r.after.constraints[0], kFeasible);
  // the price of the constraints: worse than the free optimum
  const Tuned free_run = TuneFile("tva_den_hartog.yaml");
  EXPECT_GT(r.after.objective_db, free_run.result.after.objective_db);
}

TEST(TuneConstraints, ModeOutsideBandMovesTheAbsorberModes) {
  // the free optimum's modes lie near 14.5 and 16.8 Hz; keep every mode out of [15.8, 17.5] Hz
  const std::string text = R"(model: ../models/tva_sdof.yaml
parameters:
  - {path: absorber.stiffness, lower: 200 Nm/rad, upper: 800 Nm/rad, scale: log}
  - {path: absorber.damping, lower: 0.2 Nm s/rad, upper: 10 Nm s/rad, scale: log}
objective: {kind: peak, band: [5 Hz, 30 Hz]}
constraints:
  - {mode_outside: [15.8 Hz, 17.5 Hz]}
)";
  const Tuned free_run = TuneFile("tva_den_hartog.yaml");
  bool inside = false;
  for (const auto& [fn, z] : free_run.tuner->Modes(free_run.result.tuned_si, 0)) inside = inside || (fn > 15.8 && fn < 17.5);
  ASSERT_TRUE(inside);
  const Tuned run = TuneText(text);
  ASSERT_TRUE(run.result.feasible);
  for (const auto& [fn, z] : run.tuner->Modes(run.result.tuned_si, 0)) {
    if (z < 0.5) {
      EXPECT_FALSE(fn > 15.8 + 1e-4 && fn < 17.5 - 1e-4) << fn;
    }
  }
  EXPECT_GT(run.result.after.objective_db, free_run.result.after.objective_db);
}

TEST(TuneObjectives, RmsAndOrdersAreMinimisedToo) {
  const std::string rms = R"(model: ../models/tva_sdof.yaml
parameters:
  - {path: absorber.stiffness, lower: 200 Nm/rad, upper: 800 Nm/rad, scale: log}
  - {path: absorber.damping, lower: 0.2 Nm s/rad, upper: 10 Nm s/rad, scale: log}
objective: {kind: rms, band: [10 Hz, 22 Hz]}
)";
  const Tuned r = TuneText(rms);
  EXPECT_LT(r.result.after.objective_db, r.result.before.objective_db);
  // a local minimum: no +-1 % step in either parameter lowers the rms
  for (int i = 0; i < 2; ++i) {
    for (double f : {0.99, 1.01}) {
      auto d = r.result.tuned_si;
      d[static_cast<size_t>(i)] *= f;
      EXPECT_GE(r.tuner->Evaluate(d).objective_db, r.result.after.objective_db - 1e-9);
    }
  }
  // orders: on the spinning dyno (tva_traditional.yaml) the lightly damped absorber's notch in
  // the shaft torque, put on order 1 at 900 rpm (15 Hz), means sqrt(k / J3) = 2 pi 15 Hz
  const std::string orders = R"(model: ../models/tva_traditional.yaml
parameters:
  - {path: tva.stiffness, lower: 200 Nm/rad, upper: 1500 Nm/rad}
points: [{speed: 900 rpm}]
objective: {kind: orders, orders: [1]}
)";
  models::Model m;
  TuneConfig c = ParseTuneConfig(orders, "orders.yaml", kTune, &m);
  c.solver.progress = false;
  m.parameters.Set("tva.damping", 1e-4);
  const double J3 = m.parameters.Get("J3.inertia");
  const Tuner t(std::move(c), std::move(m));
  const TuneResult o = RunTune(t);
  EXPECT_NEAR(std::sqrt(o.tuned_si[0] / J3) / (2 * models::kPi), 15, 1e-3);
  EXPECT_LT(o.after.objective_db, o.before.objective_db - 20);
}

TEST(TuneRobustness, RowsMatchDirectEvaluations) {
  const Tuned run = TuneFile("tva_den_hartog.yaml");
  const auto& r = run.result;
  ASSERT_EQ(r.robustness.size(), 3u);  // two parameters and the worst corner
  // stiffness +-2 %
  auto d = r.tuned_si;
  d[0] *= 1.02;
  const double hi = run.tuner->Evaluate(d).objective_db;
  EXPECT_NEAR(r.robustness[0].objective_high_db, hi, 1e-9);  // v + 0.02 |v| against 1.02 v: rounding apart
  EXPECT_GT(r.robustness[0].worst_change_db, 0);  // the optimum is a minimum
  EXPECT_GE(r.robustness[2].worst_change_db, std::max(r.robustness[0].worst_change_db, r.robustness[1].worst_change_db) - 1e-12);
}

std::string ErrorOf(const std::string& text) {
  try {
    models::Model m;
    (void)ParseTuneConfig(text, "bad.yaml", kTune, &m);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(TuneConfigErrors, OneLineLocatedErrors) {
  const std::string good = R"(model: ../models/tva_sdof.yaml
parameters:
  - {path: absorber.stiffness, lower: 200 Nm/rad, upper: 800 Nm/rad}
objective: {kind: peak, band: [5 Hz, 30 Hz]}
)";
  EXPECT_EQ(ErrorOf(good), "");
  auto replaced = [&](const std::string& a, const std::string& b) {
    std::string s = good;
    s.replace(s.find(a), a.size(), b);
    return ErrorOf(s);
  };
  auto expect = [](const std::string& err, const std::string& part) {
    EXPECT_NE(err.find(part), std::string::npos) << err;
    EXPECT_EQ(err.find('\n'), std::string::npos) << err;
    EXPECT_EQ(err.rfind("bad.yaml:", 0), 0u) << err;
  };
  expect(replaced("absorber.stiffness", "absorber.stifness"), "bad.yaml:3: parameters[0].path: unknown parameter 'absorber.stifness'");
  expect(replaced("[5 Hz, 30 Hz]", "[30 Hz, 5 Hz]"), "empty band");
  expect(replaced("[5 Hz, 30 Hz]", "[5 Hz, 5 Hz]"), "empty band");
  expect(replaced("band: [5 Hz, 30 Hz]", "band: [5 Hz, 30 Hz], orders: [2]"),
         "bad.yaml:4: objective.orders: orders belong to kind 'orders', not 'peak'");
  expect(replaced("kind: peak, band: [5 Hz, 30 Hz]", "kind: rms"), "bad.yaml:4: objective: missing required key 'band'");
  expect(replaced("kind: peak", "kind: peaks"), "must be one of 'peak', 'rms', 'orders'");
  expect(replaced("upper: 800 Nm/rad", "upper: 100 Nm/rad"), "inverted or empty");
  expect(replaced("upper: 800 Nm/rad", "upper: 800 Nm"), "parameters[0].upper");
  expect(replaced("lower: 200 Nm/rad", "lower: 200 Nm/rad, tolerance: 600 Nm/rad"),
         "tolerance 600 Nm/rad exceeds what 'absorber.stiffness' can lose at its lower bound 200 Nm/rad");
  expect(replaced("objective: {kind: peak, band: [5 Hz, 30 Hz]}", "points: [{speed: 1000 rpm}]\nobjective: {kind: peak, band: [5 Hz, 30 Hz]}"),
         "bad.yaml:4: points[0]: the model cannot run at this point (1000 rpm, 0 Nm)");
  expect(replaced("band: [5 Hz, 30 Hz]", "band: [5 Hz, 30 Hz], resolution: 8"), "resolution");
  expect(ErrorOf(good + "solver: {global: none, global_evaluations: 10}\n"), "global_evaluations needs a global search");
  expect(ErrorOf(good + "constraints:\n  - {ratio: [absorber.stiffness, absorber.stiffness], max: 1}\n"), "to itself");
  expect(ErrorOf(good + "constraints:\n  - {ratio: [primary.stiffness, J1.inertia], max: 1}\n"), "neither 'primary.stiffness' nor");
  EXPECT_EQ(replaced("objective:", "  - {path: absorber.damping, lower: 0 Nm s/rad, upper: 5 Nm s/rad}\nobjective:"), "");
  {  // a damping may reach 0, but not as a denominator
    std::string s2 = good;
    s2.replace(s2.find("objective:"), 10, "  - {path: absorber.damping, lower: 0 Nm s/rad, upper: 5 Nm s/rad}\nobjective:");
    expect(ErrorOf(s2 + "constraints:\n  - {ratio: [absorber.stiffness, absorber.damping], max: 1000}\n"),
           "the denominator 'absorber.damping' can be 0 within its bounds");
  }
  expect(ErrorOf(good + "confirm: {plan: plans/nothing.yaml}\n"), "confirm.plan: plan file");
  {
    std::string s3 = good;
    s3.replace(s3.find("../models/tva_sdof.yaml"), 23, "../models/ptva_sun.yaml");
    s3.replace(s3.find("absorber.stiffness, lower: 200 Nm/rad"), 37, "rubber.stiffness, lower: 10 Nm/rad");
    s3.replace(s3.find("[5 Hz, 30 Hz]"), 13, "[50 Hz, 60 Hz]");
    EXPECT_EQ(ErrorOf(s3), "");
    expect(ErrorOf(s3 + "confirm: {plan: plans/ptva_sun.yaml}\n"), "no tone in the objective's band [50, 60] Hz");
  }
  expect(replaced("lower: 200 Nm/rad", "lower: 200 Nm/rad, tolerance: 150 %"), "relative tolerance");
  expect(replaced("lower: 200 Nm/rad", "lower: 200 Nm/rad, initial: 900 Nm/rad"), "outside the bounds");
  expect(replaced("kind: peak, band: [5 Hz, 30 Hz]", "kind: orders, orders: [2]"), "speed > 0");
  expect(replaced("lower: 200 Nm/rad", "lower: 200 Nm/rad, scales: log"), "scales");
  expect(ErrorOf(good + "constraints:\n  - {ratio: [absorber.stiffness, nothing.stiffness], max: 1}\n"),
         "unknown parameter 'nothing.stiffness'");
  expect(ErrorOf(good + "constraints:\n  - {ratio: [absorber.stiffness, primary.stiffness]}\n"), "needs min, max or both");
  expect(ErrorOf(good + "constraints:\n  - {mode_outside: [20 Hz, 10 Hz]}\n"), "empty band");
  expect(ErrorOf(good + "solver: {local: newton}\n"), "'slsqp', 'cobyla'");
  expect(ErrorOf(good + "points: [{speed: 1000 rpm, label: a}, {speed: 2000 rpm, label: a}]\n"), "labelled 'a'");
  expect(replaced("../models/tva_sdof.yaml", "../models/nothing.yaml"), "does not exist");
}

}  // namespace
}  // namespace ttfit::tune
