// The virtual test on nonlinear hardware: friction loses 4 F X per cycle; the
// describing-function linear FRF agrees with the virtual test near the damper resonance; a
// centrifugal pendulum absorber's anti-resonance sits at its order in both.
#include "estimation/virtual_test/virtual_test.hpp"
#include "models/assembly.hpp"
#include "models/linear.hpp"
#include "models/model_loader.hpp"
#include "models/simulation/simulator.hpp"
#include "tests/lash_rig.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

namespace ttfit::estimation {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Plan text: stepped sine at the given tones (Hz), one point.
std::string Plan(const std::string& freqs, double speed_rpm, double mean_Nm, double amp_Nm, double df_Hz,
                 double record_s, int tones_per_record = 1) {
  return "name: t\n"
         "sampling: {fs: 2048 Hz, settle: 2 s, record: " + std::to_string(record_s) + " s}\n"
         "spectral: {df: " + std::to_string(df_Hz) + " Hz, overlap: 0.5, window: hann}\n"
         "frequencies: [" + freqs + "]\n"
         "excitation: {tones_per_record: " + std::to_string(tones_per_record) +
         ", grouping: " + (tones_per_record == 1 ? "sequential" : "spaced") + ", phases: random, seed: 5}\n"
         "points:\n"
         "  - {speed: " + std::to_string(speed_rpm) + " rpm, mean_torque: " + std::to_string(mean_Nm) +
         " Nm, amplitude: " + std::to_string(amp_Nm) + " Nm, label: p}\n";
}

//   speed source (prescribed w(t) = V sin(2 pi f t)) -> [m] --friction F tanh(w/ws)-- ground
// With V >> ws the friction is Coulomb: the energy lost per cycle is 4 F X, X = V/(2 pi f).
TEST(FrictionTimeDomain, EnergyLossPerCycleIsFourFX) {
  const std::string yaml =
      "model: friction_cycle\n"
      "nodes:\n  m: {inertia: 0.1 kg m^2}\n"
      "elements:\n"
      "  drive: {type: speed_source, node: m, bandwidth: 2000 Hz, tones: [{frequency: 2 Hz, amplitude: 30 rpm}]}\n"
      "  fric: {type: friction, between: [m, ground], torque: 5 Nm, slip_speed: 0.01 rad/s}\n"
      "operating: {speed_node: m}\n";
  const models::Model model = models::LoadModelFromString(yaml, "friction_cycle.yaml");
  const models::Assembly a(*model.network, model.parameters.values(), {});
  models::Simulator sim(a);
  sim.ResetToSteadyState();
  const double f = 2.0, period = 1.0 / f;
  std::vector<double> t;
  const int n_per = 20000;
  for (int i = 0; i <= 3 * n_per; ++i) t.push_back(i * period / n_per);  // three cycles
  const auto r = sim.Run(t, {"fric.tau", "m.w"}, nullptr);
  // Energy over the last cycle (trapezoid on the dissipated power tau * w).
  double e = 0, wmax = 0, wmin = 0;
  for (int i = 2 * n_per; i < 3 * n_per; ++i) {
    const double p0 = r.values[0][i] * r.values[1][i], p1 = r.values[0][i + 1] * r.values[1][i + 1];
    e += 0.5 * (p0 + p1) * (t[i + 1] - t[i]);
    wmax = std::max(wmax, r.values[1][i]);
    wmin = std::min(wmin, r.values[1][i]);
  }
  const double X = 0.5 * (wmax - wmin) / (2 * kPi * f);  // displacement amplitude actually imposed
  // tanh instead of sign loses O(ws/V) = 0.3 % of the work; the servo tracks to ~1e-3.
  EXPECT_NEAR(e / (4 * 5.0 * X), 1.0, 0.01) << "E = " << e << " Nm rad, X = " << X << " rad";
}

// Locked one-stage turbine damper with speed-dependent friction (the shipped truth model) at
// 2000 rpm (4 Nm friction), stepped sine across the damper mode: the describing-function
// linear TTFRF is within 5 % of the virtual test (issue "virtual test rig").
TEST(FrictionTimeDomain, DescribingFunctionMatchesVirtualTestNearResonance) {
  const models::Model model =
      models::LoadModel(std::string(TTFIT_SOURCE_DIR) + "/configs/campaigns/one_stage_td_locked/truth.yaml");
  const auto plan = signal::ParseTestPlan(Plan("8 Hz, 8.5 Hz, 9 Hz, 9.5 Hz, 10 Hz, 10.5 Hz, 11 Hz", 2000, 150, 10, 0.5, 4),
                                          "plan.yaml");
  const auto vt = RunVirtualTest(model, plan);
  const auto& p = vt.dataset.points.at(0);
  const models::Assembly a(*model.network, model.parameters.values(), {2000 * 2 * kPi / 60, 150, 10});
  const auto lin = models::ComputeTtfrf(a, p.frequency_Hz);
  ASSERT_EQ(p.frequency_Hz.size(), 7u);
  for (size_t i = 0; i < p.frequency_Hz.size(); ++i) {
    EXPECT_NEAR(p.ttfrf[i] / lin.magnitude[i], 1.0, 0.05) << p.frequency_Hz[i] << " Hz";
  }
}

//   T_m + T sin(wt) -> [J1] --lash (500 Nm/rad, 2 deg)-- [J2] --5000 Nm/rad-- dyno (held)
// 10 Nm mean: 0.02 rad into the engaged side. With 3 Nm the relative angle swings beyond it near
// the 15.1 Hz engaged mode and the lash opens over part of each cycle: the describing function
// (mean deflection kept at the mean torque) follows the virtual test, the engaged spring does not.
TEST(LashTimeDomain, DescribingFunctionMatchesVirtualTestWhereTheLashOpens) {
  const models::Model model = models::LoadModelFromString(testing::kLashRig, "lash_rig.yaml");
  const auto plan =
      signal::ParseTestPlan(Plan("6 Hz, 9 Hz, 11 Hz, 12 Hz, 13 Hz, 17 Hz, 19 Hz, 22 Hz", 1000, 10, 3, 0.5, 4), "plan.yaml");
  const auto vt = RunVirtualTest(model, plan);
  const auto& p = vt.dataset.points.at(0);
  ASSERT_EQ(p.frequency_Hz.size(), 8u);
  const models::Assembly a(*model.network, model.parameters.values(), {1000 * 2 * kPi / 60, 10, 3});
  const models::Assembly engaged(*model.network, model.parameters.values(), {1000 * 2 * kPi / 60, 10, 1e-6});
  const auto df = models::ComputeTtfrf(a, p.frequency_Hz);
  const auto lin = models::ComputeTtfrf(engaged, p.frequency_Hz);
  double worst_df = 0, worst_lin = 0;
  for (size_t i = 0; i < p.frequency_Hz.size(); ++i) {
    const double e_df = std::abs(p.ttfrf[i] / df.magnitude[i] - 1), e_lin = std::abs(p.ttfrf[i] / lin.magnitude[i] - 1);
    // the describing function keeps the first harmonic only: within 5 % where the lash opens
    EXPECT_LT(e_df, 0.05) << p.frequency_Hz[i] << " Hz: virtual test " << p.ttfrf[i] << ", describing function "
                          << df.magnitude[i] << ", engaged spring " << lin.magnitude[i];
    worst_df = std::max(worst_df, e_df);
    worst_lin = std::max(worst_lin, e_lin);
  }
  EXPECT_GT(worst_lin, 0.25) << "the test must reach amplitudes where the lash opens";
  std::printf("lash: worst error against the virtual test %.1f %% (describing function), %.1f %% (engaged spring)\n",
              100 * worst_df, 100 * worst_lin);
}

// The same rig played in records of three tones (1 Nm each, random phases, 10 Nm mean): alone no
// tone opens the lash (stepped sine: the single-tone form within 0.4 %), but the sum of a
// record's tones does near the 15 Hz mode. The lash's multiple-input describing function (its
// law sampled over each record's period, with the harmonic balance's lines) follows the tri-tone
// virtual test within 2 % rms and a fifth of the single-tone form's worst error read on the same
// test (measured: worst 5.3 % at 24 Hz, rms 1.5 %; single-tone form worst 46.9 %). Where the lash
// opens far more (1.5 Nm per tone), tones off resonance in a record with a resonant one are off by
// up to 65 % (docs/elements.md): the claim is made for moderate opening only.
TEST(LashTimeDomain, MultiToneDescribingFunctionMatchesTheTriToneVirtualTest) {
  const models::Model model = models::LoadModelFromString(testing::kLashRig, "lash_rig.yaml");
  const double kAmp = 1.0;
  const std::string tones = "6 Hz, 8 Hz, 10 Hz, 11 Hz, 12 Hz, 13 Hz, 14 Hz, 15 Hz, 16 Hz, 18 Hz, 20 Hz, 24 Hz";
  const auto tri = signal::ParseTestPlan(Plan(tones, 1000, 10, kAmp, 0.5, 4, 3), "tri.yaml");
  const auto stepped = signal::ParseTestPlan(Plan(tones, 1000, 10, kAmp, 0.5, 4, 1), "stepped.yaml");
  const auto vt3 = RunVirtualTest(model, tri).dataset.points.at(0);
  const auto vt1 = RunVirtualTest(model, stepped).dataset.points.at(0);
  const models::Assembly a(*model.network, model.parameters.values(), {1000 * 2 * kPi / 60, 10, kAmp});
  const auto recs = PlanToneRecords(tri, 0);
  ASSERT_EQ(recs.size(), 4u);
  const auto multi = models::ComputeTtfrf(a, vt3.frequency_Hz, recs);
  const auto single = models::ComputeTtfrf(a, vt3.frequency_Hz);
  ASSERT_EQ(vt1.frequency_Hz, vt3.frequency_Hz);
  double worst_multi = 0, worst_single = 0, worst_ref = 0;
  for (size_t i = 0; i < vt3.frequency_Hz.size(); ++i) {
    const double em = std::abs(multi.magnitude[i] / vt3.ttfrf[i] - 1), es = std::abs(single.magnitude[i] / vt3.ttfrf[i] - 1);
    const double er = std::abs(single.magnitude[i] / vt1.ttfrf[i] - 1);
    std::printf("  %5.1f Hz: tri-tone test %.4f, multi-tone DF %.4f (%+.2f %%), single-tone DF %.4f (%+.2f %%); stepped "
                "test %.4f (single-tone DF %+.2f %%)\n",
                vt3.frequency_Hz[i], vt3.ttfrf[i], multi.magnitude[i], 100 * (multi.magnitude[i] / vt3.ttfrf[i] - 1),
                single.magnitude[i], 100 * (single.magnitude[i] / vt3.ttfrf[i] - 1), vt1.ttfrf[i],
                100 * (single.magnitude[i] / vt1.ttfrf[i] - 1));
    worst_multi = std::max(worst_multi, em);
    worst_single = std::max(worst_single, es);
    worst_ref = std::max(worst_ref, er);
  }
  double ss = 0;
  for (size_t i = 0; i < vt3.frequency_Hz.size(); ++i) ss += std::pow(multi.magnitude[i] / vt3.ttfrf[i] - 1, 2);
  const double rms_multi = std::sqrt(ss / static_cast<double>(vt3.frequency_Hz.size()));
  std::printf("lash tri-tone: multi-tone DF worst %.2f %% rms %.2f %%, single-tone DF worst %.2f %%; stepped sine, "
              "single-tone DF worst %.2f %%\n", 100 * worst_multi, 100 * rms_multi, 100 * worst_single, 100 * worst_ref);
  EXPECT_LT(worst_ref, 0.01) << "alone, no tone may open the lash much";
  EXPECT_GT(worst_single, 0.2) << "the test must play records where the tones together open the lash";
  EXPECT_LT(worst_multi, worst_single / 5);
  EXPECT_LT(rms_multi, 0.02);
}

//   T sin(wt) -> [J_in] --k1-- [J_h + CPA (order 2)] --k2-- [J_out]    spinning at 1200 rpm
// The host is blocked where the pendulum resonates, 2 x 1200/60 = 40 Hz: both the linear FRF
// and the virtual test have their minimum there, and they agree at small amplitude.
TEST(CpaTimeDomain, AntiResonanceAtTheOrderInVirtualTestAndLinearFrf) {
  const std::string yaml =
      "model: cpa_rotor\n"
      "nodes:\n  J_in: {inertia: 0.05 kg m^2}\n  J_h: {inertia: 0.04 kg m^2}\n  J_out: {inertia: 0.06 kg m^2}\n"
      "elements:\n"
      "  k1: {type: spring_damper, between: [J_in, J_h], stiffness: 20000 Nm/rad, damping: 2 Nm s/rad}\n"
      "  k2: {type: spring_damper, between: [J_h, J_out], stiffness: 15000 Nm/rad, damping: 2 Nm s/rad}\n"
      "  cpa: {type: cpa, host: J_h, mass: 1.2 kg, pivot_radius: 80 mm, arm: 20 mm, damping: 0.003 Nm s/rad, count: 4}\n"
      "excitation: {node: J_in}\n"
      "sensors:\n  T_in: {torque_of: k1}\n  T_out: {torque_of: k2}\n"
      "operating: {speed_node: J_h}\n";
  const models::Model model = models::LoadModelFromString(yaml, "cpa_rotor.yaml");
  const auto plan = signal::ParseTestPlan(Plan("36 Hz, 38 Hz, 39 Hz, 40 Hz, 41 Hz, 42 Hz, 44 Hz", 1200, 0, 1, 0.5, 4),
                                          "plan.yaml");
  const auto vt = RunVirtualTest(model, plan);
  const auto& p = vt.dataset.points.at(0);
  const models::Assembly a(*model.network, model.parameters.values(), {1200 * 2 * kPi / 60, 0, 1});
  const auto lin = models::ComputeTtfrf(a, p.frequency_Hz);
  const auto vt_min = std::min_element(p.ttfrf.begin(), p.ttfrf.end()) - p.ttfrf.begin();
  const auto lin_min = std::min_element(lin.magnitude.begin(), lin.magnitude.end()) - lin.magnitude.begin();
  EXPECT_DOUBLE_EQ(p.frequency_Hz[static_cast<size_t>(vt_min)], 40.0);
  EXPECT_DOUBLE_EQ(p.frequency_Hz[static_cast<size_t>(lin_min)], 40.0);
  for (size_t i = 0; i < p.frequency_Hz.size(); ++i) {
    if (p.frequency_Hz[i] == 40.0) continue;  // the notch itself: both tiny, compared below
    EXPECT_NEAR(p.ttfrf[i] / lin.magnitude[i], 1.0, 0.02) << p.frequency_Hz[i] << " Hz";
  }
  EXPECT_LT(p.ttfrf[static_cast<size_t>(vt_min)], 0.1 * std::min(p.ttfrf.front(), p.ttfrf.back()));
}

}  // namespace
}  // namespace ttfit::estimation
