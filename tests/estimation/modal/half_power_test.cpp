// Half-power bandwidth on a spline-interpolated |H| against closed-form SDOF FRFs sampled at
// the dissertation's tone spacing (appendix A.3: 0.2 Hz at 8-12 Hz, 1 Hz at 13-27 Hz).
//
//   H_d = wn^2 / (wn^2 - w^2 + 2j z wn w)           (displacement / dynamic compliance form)
//   H_t = (wn^2 + 2j z wn w) / (wn^2 - w^2 + 2j z wn w)   (base-excitation transmissibility)
//
// Two separate errors: (a) the method's own bias, zeta_hp(z) - z, a property of the
// continuous |H| (closed form for H_d: SdofHalfPowerZeta), and (b) the sampling and
// interpolation error zeta_est - zeta_hp, which is what the code controls.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "estimation/modal/modal.hpp"
#include "estimation/modal/spline.hpp"
#include "frf_fixtures.hpp"

namespace ttfit::modal {
namespace {

using testing::ContinuousHalfPowerZeta;
using testing::DissertationTones;
using testing::Mag;
using testing::Sdof;
using testing::SdofHalfPowerZeta;
using testing::Transmissibility;

TEST(NaturalCubicSpline, InterpolatesKnotsAndReproducesLines) {
  const std::vector<double> x{1, 2, 2.5, 4, 7};
  std::vector<double> y;
  for (double v : x) y.push_back(3 - 0.5 * v);
  const NaturalCubicSpline s(x, y);
  for (double v : {1.0, 1.3, 2.2, 3.9, 6.5, 7.0}) EXPECT_NEAR(s(v), 3 - 0.5 * v, 1e-13);
  EXPECT_NEAR(s.Derivative(3.3), -0.5, 1e-13);
  // a parabola's interior is followed to O(h^2) curvature error; the max is found exactly
  // at a derivative root, not on a knot
  std::vector<double> xp, yp;
  for (int i = 0; i <= 20; ++i) {
    xp.push_back(i * 0.5);
    yp.push_back(-(xp.back() - 5.13) * (xp.back() - 5.13));
  }
  const NaturalCubicSpline p(xp, yp);
  EXPECT_NEAR(p.Extremum(4.0, 6.0, true), 5.13, 1e-3);
}

TEST(HalfPower, ClosedFormBiasOfTheMethodItself) {
  // The continuous reference agrees with the closed form, and the bias grows like 2 z^2:
  // 0.18 % at z = 0.03, 2.06 % at 0.1, 9.1 % at 0.2, 25.6 % at 0.3, 43 % at 0.35.
  for (double z : {0.03, 0.1, 0.2, 0.3, 0.35}) {
    const double cont = ContinuousHalfPowerZeta([&](double f) { return Sdof(f, 10, z); }, 1e-6, 40);
    EXPECT_NEAR(cont, SdofHalfPowerZeta(z), 1e-7 * z) << z;
  }
  EXPECT_NEAR(SdofHalfPowerZeta(0.1) / 0.1 - 1, 0.0206, 2e-4);
  EXPECT_NEAR(SdofHalfPowerZeta(0.3) / 0.3 - 1, 0.2559, 2e-4);
}

struct Case {
  bool transmissibility;
  double fn, zeta;
};

class HalfPowerSampled : public ::testing::TestWithParam<Case> {};

// Sampling + spline error against the continuous half-power value: < 2 % for every zeta of
// Tables 3.4-3.8 when the damper mode is in the 0.2 Hz band (fn of Tables 3.4, 3.5).
// Measured worst case 1.41 % at z = 0.03 (only 3 tones inside f1..f2); <= 0.15 % from 0.05 up.
TEST_P(HalfPowerSampled, MatchesContinuousHalfPowerWithin2Percent) {
  const Case c = GetParam();
  auto h = [&](double f) {
    return c.transmissibility ? Transmissibility(f, c.fn, c.zeta) : Sdof(f, c.fn, c.zeta);
  };
  const auto f = DissertationTones();
  const auto m = Mag(f, h);
  const auto r = ComputeHalfPower({f, m});
  ASSERT_EQ(r.status, ModalStatus::Ok) << r.message;
  ASSERT_TRUE(r.zeta.has_value());
  double f_peak = 0;
  const double cont = ContinuousHalfPowerZeta(h, 1e-6, 100, &f_peak);
  EXPECT_NEAR(*r.zeta / cont, 1.0, 0.02) << "zeta " << c.zeta;
  EXPECT_NEAR(r.fn_Hz / f_peak, 1.0, 0.0015) << "zeta " << c.zeta;  // measured <= 0.11 %
  EXPECT_LT(*r.f1_Hz, r.fn_Hz);
  EXPECT_GT(*r.f2_Hz, r.fn_Hz);
  EXPECT_GE(r.tones_in_bandwidth, 3u);
}

INSTANTIATE_TEST_SUITE_P(
    TableRange, HalfPowerSampled,
    ::testing::Values(Case{false, 9.85, 0.03}, Case{false, 9.85, 0.05}, Case{false, 9.85, 0.1},
                      Case{false, 10.88, 0.13}, Case{false, 9.85, 0.2}, Case{false, 10.88, 0.3},
                      Case{false, 9.85, 0.35}, Case{true, 9.85, 0.03}, Case{true, 10.88, 0.05},
                      Case{true, 9.85, 0.1}, Case{true, 10.88, 0.2}, Case{true, 9.85, 0.3},
                      Case{true, 10.88, 0.4}, Case{true, 9.85, 0.5}));

// Against the TRUE zeta the half-power method is within 2 % only while its own bias is:
// z <= 0.09 for either form (bias 2.06 % / 1.94 % at z = 0.1). Sampled at the dissertation
// grid, measured: +1.59 % (z 0.03), +0.59 % (0.05), +1.66 % (0.09).
TEST(HalfPower, MatchesTrueZetaWithin2PercentForLightDamping) {
  const auto f = DissertationTones();
  for (bool tr : {false, true}) {
    for (double z : {0.03, 0.039, 0.05, 0.07, 0.09}) {
      auto h = [&](double x) { return tr ? Transmissibility(x, 9.85, z) : Sdof(x, 9.85, z); };
      const auto r = ComputeHalfPower({f, Mag(f, h)});
      ASSERT_TRUE(r.zeta) << r.message;
      EXPECT_NEAR(*r.zeta / z, 1.0, 0.02) << (tr ? "transmissibility " : "sdof ") << z;
    }
  }
  // and it is NOT within 2 % at z = 0.2 (bias 9 %): compare half-power with half-power
  const auto r = ComputeHalfPower({f, Mag(f, [](double x) { return Sdof(x, 9.85, 0.2); })});
  EXPECT_GT(*r.zeta / 0.2 - 1, 0.08);
}

// The peak must be resolved: at 1 Hz spacing a z = 0.03 peak (half-power band 0.28 Hz) is
// reported with tones_in_bandwidth < 3, the flag that the value is unreliable.
TEST(HalfPower, UnderResolvedPeakIsFlagged) {
  const auto f = DissertationTones();
  const auto r = ComputeHalfPower({f, Mag(f, [](double x) { return Sdof(x, 4.75, 0.03); })});
  ASSERT_TRUE(r.zeta);
  EXPECT_LT(r.tones_in_bandwidth, 3u);
  EXPECT_GT(*r.zeta / 0.03, 2.0);  // 3.6x too large: the data cannot resolve it
}

TEST(HalfPower, LowerPointBeyondDataGivesStatusNotANumber) {
  // SDOF displacement form: |H(0)| = 1 exceeds peak/sqrt(2) for z > 0.3827, so f1 does not exist
  const auto f = DissertationTones();
  const auto r = ComputeHalfPower({f, Mag(f, [](double x) { return Sdof(x, 9.85, 0.45); })});
  EXPECT_EQ(r.status, ModalStatus::LowerPointOutsideData);
  EXPECT_FALSE(r.zeta.has_value());
  EXPECT_FALSE(r.f1_Hz.has_value());
  EXPECT_TRUE(r.f2_Hz.has_value());
  EXPECT_EQ(r.message,
            "ComputeHalfPower: |H| does not reach the half-power level peak/sqrt(2) below "
            + fmt::format("{}", r.fn_Hz) + " Hz (lowest tone 1 Hz)");
}

TEST(HalfPower, UpperPointBeyondDataAndBandEdge) {
  const auto f = testing::Tones(1, 10.4, 0.2);  // data stop just above a z = 0.1 peak at 9.8 Hz
  const auto m = Mag(f, [](double x) { return Sdof(x, 9.85, 0.1); });
  const auto r = ComputeHalfPower({f, m});
  EXPECT_EQ(r.status, ModalStatus::UpperPointOutsideData);
  EXPECT_FALSE(r.zeta);
  EXPECT_TRUE(r.f1_Hz);
  // a band that holds only the rising flank: the maximum sits on the band edge
  HalfPowerOptions o;
  o.band = FrequencyBand{2, 8};
  const auto e = ComputeHalfPower({f, m}, o);
  EXPECT_EQ(e.status, ModalStatus::ExtremumAtBandEdge);
  EXPECT_FALSE(e.zeta);
  EXPECT_NEAR(e.fn_Hz, 8.0, 1e-9);
}

TEST(HalfPower, CloseModesAreNotSeparated) {
  // z = 0.08 modes 15 % apart, the upper one higher: walking up from the lower peak meets
  // the higher one before |H| drops to peak/sqrt(2)
  const auto f = testing::Tones(2, 30, 0.2);
  std::vector<double> m;
  for (double x : f) m.push_back(std::abs(Sdof(x, 10, 0.08)) + 1.3 * std::abs(Sdof(x, 11.5, 0.08)));
  HalfPowerOptions o;
  o.band = FrequencyBand{9, 10.6};
  const auto r = ComputeHalfPower({f, m}, o);
  EXPECT_EQ(r.status, ModalStatus::NotSeparated) << r.message;
  EXPECT_FALSE(r.zeta);
}

TEST(HalfPower, BandSelectsTheDamperModeOverTheControllerMode) {
  // 1 Hz controller mode higher than the damper mode: the band picks the damper mode
  const auto f = testing::Tones(0.2, 20, 0.1);
  const auto m = Mag(f, [](double x) { return 3.0 * Sdof(x, 1.0, 0.05) + Sdof(x, 9.85, 0.05); });
  HalfPowerOptions o;
  o.band = FrequencyBand{5, 20};
  const auto r = ComputeHalfPower({f, m}, o);
  ASSERT_EQ(r.status, ModalStatus::Ok) << r.message;
  EXPECT_NEAR(r.fn_Hz, 9.85 * std::sqrt(1 - 2 * 0.05 * 0.05), 0.05);
  EXPECT_NEAR(*r.zeta, 0.05, 0.003);  // the 1 Hz mode's tail tilts the peak slightly
}

TEST(HalfPower, LowCoherenceTonesAreDropped) {
  auto f = DissertationTones();
  auto m = Mag(f, [](double x) { return Sdof(x, 9.85, 0.05); });
  std::vector<double> coh(f.size(), 0.99);
  const auto ref = ComputeHalfPower({f, m});
  // a corrupted tone next to the peak, flagged by its coherence
  std::size_t k = 0;
  for (std::size_t i = 0; i < f.size(); ++i)
    if (std::abs(f[i] - 10.2) < 1e-9) k = i;
  m[k] *= 3;
  coh[k] = 0.2;
  HalfPowerOptions o;
  o.min_coherence = 0.5;
  const auto r = ComputeHalfPower({f, m, {}, coh}, o);
  ASSERT_TRUE(r.zeta);
  EXPECT_NEAR(*r.zeta / *ref.zeta, 1.0, 0.01);
}

}  // namespace
}  // namespace ttfit::modal
