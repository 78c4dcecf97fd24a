// Anti-resonance (CPA notch, Table 3.7) and low-pass cut-off (open converter, section 4.5)
// against closed forms.
//
// Notch: N(f) = g * (1 - r^2 + 2j z r), r = f/f0 -- the reciprocal of an SDOF resonance, so
// its valley and 3 dB-up points are exactly the SDOF peak and half-power points:
//   valley at r = sqrt(1 - 2 z^2),  |N| = valley*sqrt(2) at r^2 = 1 - 2z^2 -+ 2z sqrt(1 - z^2).
#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <complex>

#include "estimation/modal/modal.hpp"
#include "frf_fixtures.hpp"

namespace ttfit::modal {
namespace {

using cd = std::complex<double>;
using testing::SdofHalfPowerZeta;
using testing::Tones;

double Notch(double f, double f0, double z, double g) {
  const double r = f / f0;
  return g * std::abs(cd(1 - r * r, 2 * z * r));
}

// Table 3.7 rows: speed, tuning order, Q. The notch is built with z = 1/(2Q) at
// f0 = order * rpm/60 and sampled with 0.1 Hz single tones over orders 1.5..2.5.
TEST(AntiResonance, ReproducesTable37MetricsOnClosedFormNotch) {
  struct Row { double rpm, order, q; };
  for (const Row row : {Row{1200, 1.960, 16.3}, Row{1500, 1.928, 15.1}, Row{1800, 1.930, 48.3},
                        Row{2000, 1.932, 107.3}}) {
    const double rev = row.rpm / 60, f0 = row.order * rev, z = 1 / (2 * row.q);
    const auto f = Tones(1.5 * rev, 2.5 * rev, 0.1);
    std::vector<double> m;
    for (double x : f) m.push_back(Notch(x, f0, z, 0.4));
    AntiResonanceOptions o;
    o.order_band = FrequencyBand{1.7, 2.3};
    const auto r = ComputeAntiResonance({f, m}, row.rpm, o);
    ASSERT_EQ(r.status, ModalStatus::Ok) << r.message;
    const double valley = f0 * std::sqrt(1 - 2 * z * z);
    const double zeta_exact = SdofHalfPowerZeta(z);  // (f2 - f1)/(2 f_valley) of the notch
    EXPECT_NEAR(r.valley_Hz / valley, 1.0, 1e-4) << row.rpm;
    // the valley of |N| sits at f0 sqrt(1 - 2z^2): 0.1 % below f0 at Q = 15
    EXPECT_NEAR(r.tuning_order / (row.order * std::sqrt(1 - 2 * z * z)), 1.0, 1e-4) << row.rpm;
    EXPECT_NEAR(r.tuning_order, row.order, 2.5e-3) << row.rpm;
    // 3 dB-up points from the spline: at Q = 107 only 6 tones lie in the 0.6 Hz bandwidth;
    // measured error < 0.001 % for every row (|N| is smooth, unlike a sharp peak)
    EXPECT_NEAR(*r.zeta / zeta_exact, 1.0, 0.01) << row.rpm;
    EXPECT_NEAR(*r.q_factor, row.q, 0.01 * row.q) << row.rpm;
    EXPECT_NEAR(*r.order_bandwidth, *r.bandwidth_Hz / rev, 1e-12);
    EXPECT_NEAR(*r.zeta, 1 / (2 * *r.q_factor), 1e-12);
    EXPECT_NEAR(*r.bandwidth_Hz, *r.f2_Hz - *r.f1_Hz, 1e-12);
  }
}

TEST(AntiResonance, NotchOnAResonanceBackgroundAndMissingUpperPoint) {
  // 2nd-order CPA notch at 40 Hz on the tail of a 12 Hz damper mode; data stop 0.3 Hz above
  // the valley, so the upper 3 dB-up point is missing
  const double z = 0.03;
  const auto f = Tones(20, 40.3, 0.1);
  std::vector<double> m;
  for (double x : f) m.push_back(Notch(x, 40, z, 1.0) * std::abs(testing::Sdof(x, 12, 0.1)));
  const auto r = ComputeAntiResonance({f, m}, 1200, {FrequencyBand{30, 40.3}, std::nullopt});
  EXPECT_EQ(r.status, ModalStatus::UpperPointOutsideData) << r.message;
  EXPECT_FALSE(r.zeta);
  EXPECT_FALSE(r.q_factor);
  EXPECT_TRUE(r.f1_Hz);
  EXPECT_NEAR(r.tuning_order, 2.0, 0.01);
}

// First-order low-pass H = G / (1 + j f/fc): |H| = G/sqrt(2) exactly at fc.
double LowPass(double f, double g, double fc) { return g / std::sqrt(1 + (f / fc) * (f / fc)); }

TEST(Cutoff, FirstOrderLowPassForEachGainMode) {
  const double g = 1.8, fc = 1.6;  // torque multiplication, hardware A/C/D low-SR cut-off
  const auto f = Tones(0.2, 20, 0.2);
  std::vector<double> m;
  for (double x : f) m.push_back(LowPass(x, g, fc));
  // zero-Hz extrapolation: 1/|H|^2 is linear in f^2, so the gain is exact and so is fc
  CutoffOptions o;
  o.gain_mode = LowFrequencyGainMode::ZeroHzExtrapolation;
  auto r = ComputeCutoff({f, m}, o);
  ASSERT_EQ(r.status, ModalStatus::Ok) << r.message;
  EXPECT_NEAR(r.low_frequency_gain, g, 1e-12);
  EXPECT_NEAR(*r.cutoff_Hz / fc, 1.0, 1e-3);  // spline on 0.2 Hz tones: measured < 1e-6
  // lowest tone (a cursor reading at 0.2 Hz): the reference is 0.8 % low, so the -3 dB point
  // moves to fc*sqrt(2(1+(f0/fc)^2) - 1) -- 1.55 % above fc
  o.gain_mode = LowFrequencyGainMode::LowestTone;
  r = ComputeCutoff({f, m}, o);
  EXPECT_NEAR(r.low_frequency_gain, LowPass(0.2, g, fc), 1e-12);
  const double x0 = 0.2 / fc;
  EXPECT_NEAR(*r.cutoff_Hz / (fc * std::sqrt(2 * (1 + x0 * x0) - 1)), 1.0, 1e-3);
  // band mean over 0.2..1 Hz
  o.gain_mode = LowFrequencyGainMode::BandMean;
  o.gain_band_max_Hz = 1.0;
  r = ComputeCutoff({f, m}, o);
  double mean = 0;
  for (double x : {0.2, 0.4, 0.6, 0.8, 1.0}) mean += LowPass(x, g, fc) / 5;
  EXPECT_NEAR(r.low_frequency_gain, mean, 1e-12);
  EXPECT_NEAR(*r.cutoff_Hz / (fc * std::sqrt(2 * g * g / (mean * mean) - 1)), 1.0, 1e-3);
}

TEST(Cutoff, ExtrapolatedGainFindsACutOffInsideItsOwnGainBand) {
  // an open converter at SR 0.2: fc = 1.6 Hz, the tones start at 1 Hz and the 0 Hz gain is
  // extrapolated from the tones up to 3 Hz, which hold the cut-off
  const auto f = Tones(1.0, 20, 0.5);
  std::vector<double> m;
  for (double x : f) m.push_back(LowPass(x, 2.0, 1.6));
  CutoffOptions o;
  o.gain_mode = LowFrequencyGainMode::ZeroHzExtrapolation;
  o.gain_band_max_Hz = 3.0;
  const auto r = ComputeCutoff({f, m}, o);
  ASSERT_EQ(r.status, ModalStatus::Ok) << r.message;
  EXPECT_NEAR(r.low_frequency_gain, 2.0, 1e-12);
  EXPECT_NEAR(*r.cutoff_Hz / 1.6, 1.0, 2e-3);  // natural spline on 0.5 Hz tones
  // a cut-off below the lowest tone is not reached (never extrapolated)
  std::vector<double> m2;
  for (double x : f) m2.push_back(LowPass(x, 2.0, 0.8));
  const auto n = ComputeCutoff({f, m2}, o);
  EXPECT_EQ(n.status, ModalStatus::CutoffNotReached);
  EXPECT_FALSE(n.cutoff_Hz);
}

// A crossing of the level is a cut-off once |H| goes on to fall 0.5 dB below it. A roll-off
// propped up by a mode (an open converter near coupling with its damper mode) may sink to a
// plateau at the level and never fall through it (no cut-off), or sink through it too slowly
// (within 0.5 dB of it over more than an octave: no cut-off, a tenth of a dB moves the crossing
// by octaves), or touch it and rise over the mode (the cut-off is the crossing after the mode).
// A first-order roll-off passes the +-0.5 dB window in 0.34 octave, a second-order one faster.
TEST(Cutoff, APlateauAtTheLevelIsNoCutoffAndATouchIsSteppedOver) {
  const auto f = Tones(0.05, 40, 0.05);
  CutoffOptions o;
  auto db_curve = [&](auto db) {
    std::vector<double> m;
    for (double x : f) m.push_back(std::pow(10.0, db(x) / 20));
    return ComputeCutoff({f, m}, o);
  };
  // 0 dB sinking to -3.2 dB: crosses the level (-3.01 dB, the 0.05 Hz tone's gain is 1 - 5e-5
  // dB) near 9.4 Hz falling 0.3 dB/octave, and never falls to -3.51 dB
  const auto r = db_curve([](double x) { return -3.2 * (1 - std::exp(-x / 3)); });
  EXPECT_EQ(r.status, ModalStatus::CutoffFlat) << r.message;
  EXPECT_FALSE(r.cutoff_Hz);
  EXPECT_EQ(ToString(r.status), "cutoff_flat");
  EXPECT_THAT(r.message, ::testing::HasSubstr("does not fall 0.5 dB below it up to the last tone 40 Hz"));
  // the same with the data ending at 9.6 Hz, just past the crossing: not confirmed either
  {
    const auto f2 = Tones(0.05, 9.6, 0.05);
    std::vector<double> m;
    for (double x : f2) m.push_back(std::pow(10.0, -3.2 * (1 - std::exp(-x / 3)) / 20));
    EXPECT_EQ(ComputeCutoff({f2, m}, o).status, ModalStatus::CutoffFlat);
  }
  // a plateau at -3.4 dB reached steeply, -3.4 (1 - exp(-(f / 10 Hz)^3)): the crossing at 12.9 Hz
  // falls 1.8 dB/octave, yet |H| never falls to -3.51 dB
  const auto steep = db_curve([](double x) { return -3.4 * (1 - std::exp(-std::pow(x / 10, 3))); });
  EXPECT_EQ(steep.status, ModalStatus::CutoffFlat) << steep.message;
  EXPECT_THAT(steep.message, ::testing::HasSubstr("Hz but does not fall")) << steep.message;
  // the same plateau 0.3 dB lower: the lower edge is passed at 16.4 Hz, 0.6 octave after the
  // upper one at 10.8 Hz: a cut-off
  const auto lower = db_curve([](double x) { return -3.7 * (1 - std::exp(-std::pow(x / 10, 3))); });
  ASSERT_EQ(lower.status, ModalStatus::Ok) << lower.message;
  EXPECT_NEAR(*lower.cutoff_Hz, 10 * std::cbrt(std::log(3.7 / (3.7 - 3.0103))), 0.02);
  // sinking through the level at 0.75 dB/octave, -0.75 log2(1 + f / 1 Hz): within 0.5 dB of it
  // from 9.2 to 24.7 Hz, 1.4 octaves
  const auto slow = db_curve([](double x) { return -0.75 * std::log2(1 + x); });
  EXPECT_EQ(slow.status, ModalStatus::CutoffFlat) << slow.message;
  EXPECT_THAT(slow.message, ::testing::HasSubstr("octaves"));
  // a touch: the plateau dips 0.1 dB below the level near 12 Hz, a mode at 20 Hz lifts |H| 2 dB
  // above it, and the roll-off after the mode crosses for good: the cut-off is that crossing
  const auto touch_db = [](double x) {
    return -3.11 * (1 - std::exp(-x / 3)) + 2.5 * std::exp(-std::pow((x - 20) / 3, 2)) - 0.2 * std::pow(std::max(0.0, x - 22), 1.5);
  };
  const auto touch = db_curve(touch_db);
  ASSERT_EQ(touch.status, ModalStatus::Ok) << touch.message;
  double lo = 22, hi = 40;  // the analytic crossing after the mode, by bisection
  const double level_db = 20 * std::log10(std::pow(10.0, touch_db(0.05) / 20) / std::sqrt(2.0));
  for (int i = 0; i < 60; ++i) (touch_db(0.5 * (lo + hi)) > level_db ? lo : hi) = 0.5 * (lo + hi);
  EXPECT_GT(*touch.cutoff_Hz, 22);
  EXPECT_NEAR(*touch.cutoff_Hz, lo, 0.01);
  // a first-order roll-off with a lightly damped mode at 50 Hz after it (zeta 0.05): at 5 Hz the
  // mode adds 1 % to |H| and the roll-off falls through the window: the cut-off is the roll-off's.
  // At 15 Hz the mode props the roll-off up (|H| hovers within 0.3 dB of the level from 22 to
  // 32 Hz and rises 12 dB over the mode): the cut-off is the crossing after the mode
  const auto f3 = Tones(0.05, 80, 0.05);
  const auto with_mode = [&](double fc) {
    std::vector<double> m;
    for (double x : f3) {
      const double r2 = x / 50;
      m.push_back(LowPass(x, 1.0, fc) / std::sqrt(std::pow(1 - r2 * r2, 2) + std::pow(2 * 0.05 * r2, 2)));
    }
    return ComputeCutoff({f3, m}, o);
  };
  const auto apart = with_mode(5.0);
  ASSERT_EQ(apart.status, ModalStatus::Ok) << apart.message;
  {
    const auto h = [](double x) {
      const double r2 = x / 50;
      return LowPass(x, 1.0, 5.0) / std::sqrt(std::pow(1 - r2 * r2, 2) + std::pow(2 * 0.05 * r2, 2));
    };
    double a = 4, b = 7;  // where |H| = |H(0.05 Hz)| / sqrt(2), by bisection: 5.10 Hz
    for (int i = 0; i < 60; ++i) (h(0.5 * (a + b)) > h(0.05) / std::sqrt(2.0) ? a : b) = 0.5 * (a + b);
    EXPECT_NEAR(*apart.cutoff_Hz / a, 1.0, 1e-3);
  }
  const auto propped = with_mode(15.0);
  ASSERT_EQ(propped.status, ModalStatus::Ok) << propped.message;
  EXPECT_GT(*propped.cutoff_Hz, 52.0);
  std::vector<double> lp, lp2;
  for (double x : f) {
    lp.push_back(LowPass(x, 1.0, 5.0));
    const double r2 = x / 5.0;
    lp2.push_back(1 / std::sqrt(std::pow(1 - r2 * r2, 2) + std::pow(2 * 0.7 * r2, 2)));
  }
  const auto ok = ComputeCutoff({f, lp}, o);
  ASSERT_EQ(ok.status, ModalStatus::Ok) << ok.message;
  EXPECT_NEAR(*ok.cutoff_Hz / 5.0, 1.0, 1e-3);
  const auto ok2 = ComputeCutoff({f, lp2}, o);
  ASSERT_EQ(ok2.status, ModalStatus::Ok) << ok2.message;
  // zeta 0.7: |H|^2 = 1 / (1 - 0.04 r^2 + r^4) is 1/2 at r^2 = 0.02 + sqrt(1.0004)
  EXPECT_NEAR(*ok2.cutoff_Hz / (5.0 * std::sqrt(0.02 + std::sqrt(1.0004))), 1.0, 1e-3);
}

TEST(Cutoff, LowFrequencyBumpAndNotReached) {
  // hardware B at high SR: a small peak before the cut-off is stepped over
  const auto f = Tones(0.2, 30, 0.2);
  std::vector<double> m;
  for (double x : f) m.push_back(std::abs(testing::Transmissibility(x, 3.0, 0.4)) * LowPass(x, 1, 7));
  const auto r = ComputeCutoff({f, m});
  ASSERT_EQ(r.status, ModalStatus::Ok);
  EXPECT_GT(*r.cutoff_Hz, 3.0);
  // data stop before the cut-off
  const auto f2 = Tones(0.2, 1.0, 0.2);
  std::vector<double> m2;
  for (double x : f2) m2.push_back(LowPass(x, 1.8, 4.6));
  const auto n = ComputeCutoff({f2, m2});
  EXPECT_EQ(n.status, ModalStatus::CutoffNotReached);
  EXPECT_FALSE(n.cutoff_Hz);
  EXPECT_EQ(n.message,
            fmt::format("ComputeCutoff: |H| stays above gain/sqrt(2) = {} up to the last tone 1 Hz",
                        LowPass(0.2, 1.8, 4.6) / std::sqrt(2.0)));
}

}  // namespace
}  // namespace ttfit::modal

// The relative-phase extremum (section 5.6): a bump of 60 deg (Lorentzian, half-width 0.5 Hz)
// at 40.3 Hz on a phase rising 2 deg/Hz, wrapped to [-180, 180) and offset by whole turns, read
// on tones every 0.2 Hz in orders 1.8-2.2 at 1200 rpm: the phase peaks where the bump falls as
// fast as the line rises, 40.304 Hz, within the parabola's error of it.
TEST(PhaseExtremum, FindsTheBumpThroughWrappingAndRefusesWhatIsNotThere) {
  std::vector<double> f, mag, ph;
  for (double x = 30; x <= 50 + 1e-9; x += 0.2) {
    f.push_back(x);
    mag.push_back(1.0);
    const double v = 170 + 2 * (x - 30) + 60 / (1 + std::pow((x - 40.3) / 0.5, 2)) + 720;
    ph.push_back(std::fmod(v + 180, 360) - 180);
  }
  const auto r = ttfit::modal::ComputePhaseExtremum(ttfit::modal::FrfView{f, mag, ph}, 1200, {1.8, 2.2});
  ASSERT_TRUE(r);
  EXPECT_NEAR(r->frequency_Hz, 40.3, 0.02);
  EXPECT_NEAR(r->order, r->frequency_Hz / 20, 1e-12);
  EXPECT_GT(r->deviation_deg, 50);
  // a valley is found the same way
  for (auto& v : ph) v = -v;
  const auto valley = ttfit::modal::ComputePhaseExtremum(ttfit::modal::FrfView{f, mag, ph}, 1200, {1.8, 2.2});
  ASSERT_TRUE(valley);
  EXPECT_NEAR(valley->frequency_Hz, 40.3, 0.02);
  EXPECT_LT(valley->deviation_deg, -50);
  // fewer than 3 tones in the band, or a phase without a peak or valley in it (46-49 Hz: the
  // bump's tail falls by less than the slope rises): nothing
  EXPECT_FALSE(ttfit::modal::ComputePhaseExtremum(ttfit::modal::FrfView{f, mag, ph}, 1200, {2.0, 2.01}));
  for (auto& v : ph) v = -v;
  EXPECT_FALSE(ttfit::modal::ComputePhaseExtremum(ttfit::modal::FrfView{f, mag, ph}, 1200, {2.3, 2.45}));
  // no phases, a bad band or speed: one line
  EXPECT_THROW(ttfit::modal::ComputePhaseExtremum(ttfit::modal::FrfView{f, mag}, 1200, {1.8, 2.2}), std::invalid_argument);
  EXPECT_THROW(ttfit::modal::ComputePhaseExtremum(ttfit::modal::FrfView{f, mag, ph}, 1200, {2.2, 1.8}), std::invalid_argument);
  EXPECT_THROW(ttfit::modal::ComputePhaseExtremum(ttfit::modal::FrfView{f, mag, ph}, 0, {1.8, 2.2}), std::invalid_argument);
}
