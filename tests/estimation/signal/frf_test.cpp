// Spectral processing against closed-form answers and the lab's MATLAB conventions.
#include "estimation/signal/frf.hpp"
#include "estimation/signal/multisine.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

namespace ttfit::signal {
namespace {

using cd = std::complex<double>;
constexpr double kPi = std::numbers::pi;

double WrapDeg(double d) {
  d = std::fmod(d, 360.0);
  if (d <= -180) d += 360;
  if (d > 180) d -= 360;
  return d;
}

template <class F>
std::string MessageOf(F&& f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "<no std::invalid_argument>";
}

// ---- windows and segmentation ------------------------------------------------------------

TEST(Window, MatlabSymmetricValues) {
  // hann(5) = [0 .5 1 .5 0]; flattopwin(5)(1) = -4.21051e-4 (MATLAB), centre = sum of |a_i|.
  const auto h = MakeWindow(Window::Hann, 5);
  const std::vector<double> h_ref{0, 0.5, 1, 0.5, 0};
  for (int i = 0; i < 5; ++i) EXPECT_NEAR(h[i], h_ref[i], 1e-15);
  const auto ft = MakeWindow(Window::FlatTop, 5);
  EXPECT_NEAR(ft[0], -4.21051e-4, 1e-9);
  EXPECT_NEAR(ft[2], 0.21557895 + 0.41663158 + 0.277263158 + 0.083578947 + 0.006947368, 1e-15);
  // sum of symmetric Hann is (N-1)/2, so 1/mean(w) = 2N/(N-1); periodic Hann: exactly 2.
  EXPECT_NEAR(AmplitudeCorrection(MakeWindow(Window::Hann, 100)), 200.0 / 99.0, 1e-13);
  EXPECT_NEAR(AmplitudeCorrection(MakeWindow(Window::Hann, 100, WindowSymmetry::Periodic)), 2.0, 1e-13);
  EXPECT_DOUBLE_EQ(AmplitudeCorrection(MakeWindow(Window::Uniform, 7)), 1.0);
}

TEST(Window, ParseAndName) {
  EXPECT_EQ(ParseWindow("Hann"), Window::Hann);
  EXPECT_EQ(ParseWindow("hanning"), Window::Hann);
  EXPECT_EQ(ParseWindow("FLATTOP"), Window::FlatTop);
  EXPECT_EQ(ParseWindow("uniform"), Window::Uniform);
  for (Window w : {Window::Uniform, Window::Hann, Window::FlatTop}) EXPECT_EQ(ParseWindow(WindowName(w)), w);
  EXPECT_EQ(MessageOf([] { ParseWindow("kaiser"); }),
            "unknown window 'kaiser' (expected uniform, hann or flattop)");
}

TEST(Segmentation, MatchesMatlabBlockCount) {
  SpectralSettings s;  // df 0.1, overlap 0.5
  // 20 s at 2048 Hz: N = 20480, MATLAB: 2 aligned + 1 shifted = 3 blocks.
  auto seg = ComputeSegmentation(40960, 2048, s);
  EXPECT_EQ(seg.block_length, 20480u);
  EXPECT_EQ(seg.hop, 10240u);
  EXPECT_EQ(seg.n_blocks, 3u);
  EXPECT_EQ(seg.used_samples, 40960u);
  EXPECT_EQ(seg.n_bins, 10241u);
  EXPECT_DOUBLE_EQ(seg.bin_Hz, 0.1);
  // A partial tail is not used.
  seg = ComputeSegmentation(40960 + 777, 2048, s);
  EXPECT_EQ(seg.n_blocks, 3u);
  EXPECT_EQ(seg.used_samples, 40960u);
  s.overlap = 0;
  EXPECT_EQ(ComputeSegmentation(40960, 2048, s).n_blocks, 2u);
  s.overlap = 0.75;
  EXPECT_EQ(ComputeSegmentation(40960, 2048, s).n_blocks, 5u);
}

// The lab's AvgAutopower on a record of Ntot = m*N samples: reshape into m aligned blocks plus
// m-1 blocks shifted by N/2, window, DSP_fft (fft/N, bins 1.. doubled), times 1/mean(w),
// average |X|^2. Implemented here literally with a naive DFT.
std::vector<double> MatlabAvgAutopower(const std::vector<double>& x, std::size_t N, Window wk) {
  const auto w = MakeWindow(wk, N);
  double mean_w = 0;
  for (double v : w) mean_w += v / N;
  std::vector<std::size_t> starts;
  for (std::size_t s = 0; s + N <= x.size(); s += N) starts.push_back(s);           // Newin_1
  for (std::size_t s = N / 2; s + N <= x.size() - N / 2; s += N)
    starts.push_back(s);                                                              // Newin_2
  const std::size_t nb = N % 2 == 0 ? N / 2 + 1 : (N + 1) / 2;
  std::vector<double> g(nb, 0.0);
  for (std::size_t s : starts) {
    for (std::size_t k = 0; k < nb; ++k) {
      cd acc = 0;
      for (std::size_t n = 0; n < N; ++n)
        acc += x[s + n] * w[n] * std::polar(1.0, -2 * kPi * double(k) * double(n) / double(N));
      acc /= double(N);
      if (k > 0) acc *= 2.0;
      acc /= mean_w;
      g[k] += std::norm(acc);
    }
  }
  for (auto& v : g) v /= double(starts.size());
  return g;
}

TEST(Spectra, AutopowerEqualsMatlabProcedure) {
  // N = 64, Ntot = 4N: MATLAB averages 4 + 3 = 7 blocks; random-ish data.
  const std::size_t N = 64;
  const auto x = GaussianNoise(4 * N, 1.0, 7);
  SpectralSettings s;
  s.df_Hz = 1.0;  // fs = 64 Hz -> N = 64
  for (Window wk : {Window::Uniform, Window::Hann, Window::FlatTop}) {
    s.window = wk;
    const auto ours = ComputeAutoSpectrum(x, 64.0, s);
    const auto ref = MatlabAvgAutopower(x, N, wk);
    ASSERT_EQ(ours.segmentation.n_blocks, 7u);
    ASSERT_EQ(ours.gxx.size(), ref.size());
    for (std::size_t k = 0; k < ref.size(); ++k)
      EXPECT_NEAR(ours.gxx[k], ref[k], 1e-12 * (1 + ref[k])) << WindowName(wk) << " bin " << k;
    EXPECT_DOUBLE_EQ(ours.frequency_Hz[5], 5.0);
  }
}

// ---- amplitudes and phases of multi-sines ------------------------------------------------

// The lab's tri-tone (Figure 4.6: 2.2, 18, 62 Hz) on a 150 Nm mean, 20 s at 2048 Hz.
MultiSine TriTone() {
  MultiSine m;
  m.mean = 150;
  m.tones = {{2.2, 10.0, 30.0}, {18.0, 5.0, 200.0}, {62.0, 2.0, 300.0}};
  return m;
}

// Leakage bound for the symmetric windows at an on-bin line: another spectral line of
// amplitude a at integer bin distance d contributes at most c*a/(N*d) to |X| (Hann: the
// cos(2 pi n/(N-1)) term is 1/N bin off the grid, |W(d)|/W(0) ~ 1/(N d); flat-top: the same
// for its 4 cosines, weighted sum(a_i)/a0 ~ 3.6). We use c = 5, summed over the mean (weight 2,
// it is not doubled like the others), the other tones and all images at -f.
double SymmetricLeakageBound(const MultiSine& m, double f, double bin_Hz, std::size_t N) {
  const double k = f / bin_Hz;
  double b = 2.0 * std::abs(m.mean) / (N * k);
  for (const auto& t : m.tones) {
    const double kt = t.frequency_Hz / bin_Hz;
    if (std::abs(kt - k) > 0.5) b += t.amplitude / (N * std::abs(kt - k));
    b += t.amplitude / (N * (kt + k));
  }
  return 5.0 * b;
}

struct WindowCase {
  Window window;
  WindowSymmetry symmetry;
};

class AmplitudePhase : public ::testing::TestWithParam<WindowCase> {};

TEST_P(AmplitudePhase, OnBinTonesGiveExactAmplitudeAndPhase) {
  const auto [wk, sym] = GetParam();
  const double fs = 2048;
  const MultiSine m = TriTone();
  const auto x = m.Sample(fs, 40960);
  SpectralSettings s;
  s.window = wk;
  s.symmetry = sym;
  const std::vector<double> tones{2.2, 18.0, 62.0};
  const auto r = ComputeToneResponse(x, x, fs, tones, s);
  const auto block = LinearSpectrum(std::span<const double>(x).first(20480), wk, sym);
  const bool exact = wk == Window::Uniform || sym == WindowSymmetry::Periodic;
  for (std::size_t i = 0; i < tones.size(); ++i) {
    const double A = m.tones[i].amplitude;
    // Uniform and periodic Hann/flat-top: no leakage between on-bin lines >= 5 bins apart, so
    // exact to rounding (sums of 20480 terms: ~1e-12 relative).
    const double tol = exact ? 1e-11 * A : SymmetricLeakageBound(m, tones[i], 0.1, 20480);
    EXPECT_NEAR(r[i].amplitude_x, A, tol) << WindowName(wk) << " " << tones[i] << " Hz";
    EXPECT_NEAR(r[i].ratio, 1.0, 1e-12);
    EXPECT_NEAR(r[i].coherence, 1.0, 1e-12);
    EXPECT_NEAR(r[i].phase_deg, 0.0, 1e-9);
    const cd X = block[static_cast<std::size_t>(std::lround(tones[i] / 0.1))];
    EXPECT_NEAR(std::abs(X), A, tol);
    // sin(w t + phi) has spectrum angle phi - 90 deg; angle error <= |dX|/|X| rad.
    EXPECT_NEAR(WrapDeg(std::arg(X) * 180 / kPi - (m.tones[i].phase_deg - 90.0)), 0.0,
                (tol / A) * 180 / kPi + 1e-9);
  }
  // The symmetric-window leakage is real but negligible for well-spaced tones: the bound
  // above is conservative (the two halves of each cosine term cancel to ~1/(N d^2)); the
  // observed error is ~1.5e-6 relative at 2.2 Hz (22 bins from the 150 Nm mean), check 1e-5.
  if (!exact) {
    for (std::size_t i = 0; i < tones.size(); ++i)
      EXPECT_LT(std::abs(r[i].amplitude_x - m.tones[i].amplitude) / m.tones[i].amplitude, 1e-5);
  }
}

INSTANTIATE_TEST_SUITE_P(
    Windows, AmplitudePhase,
    ::testing::Values(WindowCase{Window::Uniform, WindowSymmetry::Symmetric},
                      WindowCase{Window::Hann, WindowSymmetry::Symmetric},
                      WindowCase{Window::FlatTop, WindowSymmetry::Symmetric},
                      WindowCase{Window::Hann, WindowSymmetry::Periodic},
                      WindowCase{Window::FlatTop, WindowSymmetry::Periodic}));

TEST(Spectra, FullSpectrumAgreesWithToneExtraction) {
  const double fs = 2048;
  const auto x = TriTone().Sample(fs, 40960);
  MultiSine my = TriTone();
  for (auto& t : my.tones) {
    t.amplitude *= 0.7;
    t.phase_deg -= 40;
  }
  const auto y = my.Sample(fs, 40960);
  SpectralSettings s;  // Hann, 50 %
  const auto full = ComputeAveragedSpectra(x, y, fs, s);
  const std::vector<double> tones{2.2, 18.0, 62.0};
  const auto r = ComputeToneResponse(x, y, fs, tones, s);
  for (std::size_t i = 0; i < tones.size(); ++i) {
    const std::size_t k = static_cast<std::size_t>(std::lround(tones[i] / 0.1));
    EXPECT_NEAR(full.frequency_Hz[k], tones[i], 1e-12);
    EXPECT_NEAR(std::sqrt(full.gxx[k]), r[i].amplitude_x, 1e-10);
    EXPECT_NEAR(std::sqrt(full.gyy[k]), r[i].amplitude_y, 1e-10);
    EXPECT_NEAR(std::abs(full.gxy[k] / full.gxx[k] - r[i].h1), 0.0, 1e-10);
  }
  // The autopower away from the lines is leakage only: the largest value between the tones
  // (3..17 Hz) is far below the tone powers.
  const auto ax = ComputeAutoSpectrum(x, fs, s);
  double max_between = 0;
  for (std::size_t k = 40; k < 170; ++k) max_between = std::max(max_between, ax.gxx[k]);
  EXPECT_LT(max_between, 1e-6 * ax.gxx[22]);
  // DC: the mean, not doubled (symmetric-Hann leakage of the tones: ~1e-6 Nm)
  EXPECT_NEAR(std::sqrt(ax.gxx[0]), 150.0, 1e-5);
}

// ---- transfer functions ------------------------------------------------------------------

TEST(ToneResponse, ScaledDelayedCopyGivesGainAndPhase) {
  // y(t) = a x(t - tau): H = a exp(-i 2 pi f tau).
  const double fs = 2048, a = 0.37, tau = 0.0123;
  const MultiSine mx = TriTone();
  MultiSine my;
  my.mean = a * mx.mean;
  for (const auto& t : mx.tones)
    my.tones.push_back({t.frequency_Hz, a * t.amplitude, t.phase_deg - 360.0 * t.frequency_Hz * tau});
  const auto x = mx.Sample(fs, 40960), y = my.Sample(fs, 40960);
  const std::vector<double> tones{2.2, 18.0, 62.0};
  for (Window wk : {Window::Uniform, Window::Hann, Window::FlatTop}) {
    SpectralSettings s;
    s.window = wk;
    s.symmetry = WindowSymmetry::Periodic;  // exact case; the symmetric one is checked below
    const auto r = ComputeToneResponse(x, y, fs, tones, s);
    for (std::size_t i = 0; i < 3; ++i) {
      const cd H = std::polar(a, -2 * kPi * tones[i] * tau);
      EXPECT_NEAR(r[i].ratio, a, 1e-12);
      EXPECT_NEAR(std::abs(r[i].h1 - H), 0.0, 1e-12);
      EXPECT_NEAR(std::abs(r[i].h2 - H), 0.0, 1e-12);
      EXPECT_NEAR(r[i].phase_deg, WrapDeg(-360.0 * tones[i] * tau), 1e-9);
      EXPECT_NEAR(r[i].coherence, 1.0, 1e-12);
      EXPECT_NEAR(r[i].amplitude_y, a * mx.tones[i].amplitude, 1e-11);
    }
    s.symmetry = WindowSymmetry::Symmetric;  // MATLAB default: leakage-limited, < 1e-3
    const auto rs = ComputeToneResponse(x, y, fs, tones, s);
    for (std::size_t i = 0; i < 3; ++i) {
      EXPECT_NEAR(rs[i].ratio, a, 1e-3 * a);
      EXPECT_NEAR(rs[i].phase_deg, WrapDeg(-360.0 * tones[i] * tau), 0.06);
      EXPECT_GT(rs[i].coherence, 1.0 - 1e-6);
    }
  }
}

// Coherence with independent white noise n (variance sigma^2) on the output: per bin the noise
// autopower is Gnn = 4 sigma^2/N * mean(w^2)/mean(w)^2 (= 4 sigma^2/N, uniform window), so
//   gamma^2 = Gxx |H|^2 / (Gxx |H|^2 + Gnn).
// With a deterministic on-bin input (|X| = A in every block), nd non-overlapping blocks and
// circular Gaussian noise bins N_j (independent across blocks and bins for the uniform window):
//   est = (S + |z|^2)/(S + p),  S = |H|^2 A^2 + 2|H| A Re z,  z = <e^{-i th} N_j>, p = <|N_j|^2>,
// so to first order  sd(est)^2 = [g(1-g)]^2/nd + [2 r^1.5/(1+r)^2]^2/(2 nd), r = Gnn/(|H|A)^2,
// and the bias is O((1-g)/nd). Over 30 tones (independent bins) the mean must lie within
// 4 sd/sqrt(30) + 3(1-g)/nd of g, each tone within 5 sd.
class NoisyCoherence : public ::testing::TestWithParam<double> {};

TEST_P(NoisyCoherence, MatchesClosedForm) {
  const double gamma2 = GetParam();
  const double fs = 512, H = 2.0, A = 1.0;
  const std::size_t N = 512, nd = 200;
  SpectralSettings s;
  s.df_Hz = 1.0;
  s.overlap = 0.0;
  s.window = Window::Uniform;
  const double gnn = (H * A) * (H * A) * (1 - gamma2) / gamma2;
  const double sigma = std::sqrt(gnn * N / 4.0);
  MultiSine m;
  std::vector<double> tones;
  for (int i = 0; i < 30; ++i) {
    tones.push_back(10.0 + 7.0 * i);  // 10..213 Hz, 7 bins apart
    m.tones.push_back({tones.back(), A, 37.0 * i});
  }
  const auto x = m.Sample(fs, N * nd);
  const auto n = GaussianNoise(N * nd, sigma, 2024);
  std::vector<double> y(x.size());
  for (std::size_t i = 0; i < x.size(); ++i) y[i] = H * x[i] + n[i];
  const auto r = ComputeToneResponse(x, y, fs, tones, s);
  const double rr = gnn / (H * A * H * A);
  const double sd = std::sqrt(std::pow(gamma2 * (1 - gamma2), 2) / nd +
                              std::pow(2 * std::pow(rr, 1.5) / std::pow(1 + rr, 2), 2) / (2.0 * nd));
  double mean = 0;
  for (const auto& t : r) {
    EXPECT_NEAR(t.coherence, gamma2, 5 * sd + 3 * (1 - gamma2) / nd) << t.frequency_Hz;
    mean += t.coherence / r.size();
    EXPECT_NEAR(t.amplitude_x, A, 1e-12);
  }
  EXPECT_NEAR(mean, gamma2, 4 * sd / std::sqrt(30.0) + 3 * (1 - gamma2) / nd);
  // H1 is unbiased by output noise: |H1| within a few sd of H (sd |H1| ~ sqrt(Gnn/(2 nd))/A).
  for (const auto& t : r) EXPECT_NEAR(std::abs(t.h1), H, 5 * std::sqrt(gnn / (2.0 * nd)) / A);
}

INSTANTIATE_TEST_SUITE_P(Snr, NoisyCoherence, ::testing::Values(0.8, 0.5, 0.95));

TEST(ToneResponse, RecordResponseFourPaths) {
  const double fs = 1024;
  SpectralSettings s;
  s.df_Hz = 0.5;
  MultiSine tin;
  tin.mean = 100;
  tin.tones = {{3.0, 10, 0}, {20.5, 10, 90}};
  RecordSignals rec;
  rec.fs_Hz = fs;
  rec.tones_Hz = {3.0, 20.5};
  rec.t_in_Nm = tin.Sample(fs, 8192);
  auto scaled = [&](double g, double dphi, double mean) {
    MultiSine o = tin;
    o.mean = mean;
    for (auto& t : o.tones) {
      t.amplitude *= g;
      t.phase_deg += dphi;
    }
    return o.Sample(fs, 8192);
  };
  rec.t_out_Nm = scaled(0.5, -30, 100);
  auto only_t = ComputeRecordResponse(rec, s);
  EXPECT_EQ(only_t.t_out_t_in.size(), 2u);
  EXPECT_TRUE(only_t.s_out_t_in.empty() && only_t.t_out_s_in.empty() && only_t.s_out_s_in.empty());
  rec.s_in_rpm = scaled(3.0, 10, 900);
  rec.s_out_rpm = scaled(6.0, 20, 900);
  const auto r = ComputeRecordResponse(rec, s);
  ASSERT_EQ(r.s_out_s_in.size(), 2u);
  for (std::size_t i = 0; i < 2; ++i) {
    EXPECT_NEAR(r.t_out_t_in[i].ratio, 0.5, 1e-3);
    EXPECT_NEAR(r.t_out_t_in[i].phase_deg, -30, 0.1);
    EXPECT_NEAR(r.s_out_t_in[i].ratio, 6.0, 6e-3);
    EXPECT_NEAR(r.s_out_t_in[i].phase_deg, 20, 0.1);
    EXPECT_NEAR(r.t_out_s_in[i].ratio, 0.5 / 3.0, 1e-3);
    EXPECT_NEAR(r.t_out_s_in[i].phase_deg, -40, 0.1);
    EXPECT_NEAR(r.s_out_s_in[i].ratio, 2.0, 2e-3);
    EXPECT_NEAR(r.s_out_s_in[i].phase_deg, 10, 0.1);
    // The same as the pairwise function.
    const auto p = ComputeToneResponse(rec.s_in_rpm, rec.s_out_rpm, fs, rec.tones_Hz, s);
    EXPECT_DOUBLE_EQ(p[i].ratio, r.s_out_s_in[i].ratio);
  }
  rec.s_out_rpm.pop_back();
  EXPECT_EQ(MessageOf([&] { ComputeRecordResponse(rec, s); }),
            "signals t_in and s_out have unequal lengths (8192 vs 8191 samples)");
}

// ---- errors -------------------------------------------------------------------------------

TEST(ToneResponseErrors, MessagesArePinned) {
  const double fs = 2048;
  const auto x = TriTone().Sample(fs, 40960);
  SpectralSettings s;
  auto run = [&](std::vector<double> tones, std::size_t ny = 40960, std::size_t nx = 40960) {
    return MessageOf([&] {
      ComputeToneResponse(std::span<const double>(x).first(nx), std::span<const double>(x).first(ny), fs, tones, s);
    });
  };
  EXPECT_EQ(run({2.2, 2.23}),
            "tone 2.23 Hz is off the bin grid: nearest bin 2.2 Hz is 0.03 Hz away (df = 0.1 Hz, "
            "tolerance 0.01 Hz)");
  EXPECT_EQ(run({1024.0}), "tone 1024 Hz is at or above Nyquist (1024 Hz at fs = 2048 Hz)");
  EXPECT_EQ(run({1500.0}), "tone 1500 Hz is at or above Nyquist (1024 Hz at fs = 2048 Hz)");
  EXPECT_EQ(run({0.0}), "tone 0 Hz must be > 0");
  EXPECT_EQ(run({2.2}, 1000, 1000),
            "record of 1000 samples (0.48828125 s) is shorter than one block of N = 20480 samples "
            "(1/df = 10 s)");
  EXPECT_EQ(run({2.2}, 40959), "signals x and y have unequal lengths (40960 vs 40959 samples)");
  // within the tolerance is accepted (TC_extract's +-0.01 Hz) and taken at the bin
  EXPECT_EQ(run({2.205}), "<no std::invalid_argument>");
  s.overlap = 1.0;
  EXPECT_EQ(run({2.2}), "overlap = 1 must be in [0, 1)");
  // zero input power at a tone is a failed computation, not bad input
  const std::vector<double> zeros(40960, 0.0), tone{2.2};
  s.overlap = 0.5;
  EXPECT_THROW(ComputeToneResponse(zeros, x, fs, tone, s), std::runtime_error);
}

TEST(Phase, UnwrapLikeMatlab) {
  const std::vector<double> p{170, -175, -160, 178, 10};
  const auto u = UnwrapPhaseDeg(p);
  const std::vector<double> ref{170, 185, 200, 178, 10};
  for (std::size_t i = 0; i < p.size(); ++i) EXPECT_DOUBLE_EQ(u[i], ref[i]);
}

TEST(MultiSine, GeneratorAndNoiseAreDeterministic) {
  MultiSine m;
  m.mean = 1.5;
  m.tones = {{1.0, 2.0, 90.0}};
  EXPECT_NEAR(m.Evaluate(0.0), 3.5, 1e-15);   // 1.5 + 2 sin(90 deg)
  EXPECT_NEAR(m.Evaluate(0.25), 1.5, 1e-15);  // sin(180 deg)
  const auto v = m.Sample(4.0, 3, 0.0);
  EXPECT_NEAR(v[2], -0.5, 1e-14);
  const auto a = GaussianNoise(20000, 2.0, 11), b = GaussianNoise(20000, 2.0, 11);
  EXPECT_EQ(a, b);
  double mean = 0, var = 0;
  for (double x : a) mean += x / a.size();
  for (double x : a) var += (x - mean) * (x - mean) / (a.size() - 1);
  // sample mean sd = 2/sqrt(20000) = 0.014; variance sd = 4 sqrt(2/20000) = 0.04
  EXPECT_NEAR(mean, 0.0, 0.06);
  EXPECT_NEAR(var, 4.0, 0.16);
  EXPECT_EQ(UniformFromBits(0), 0.0);
  EXPECT_LT(UniformFromBits(~0ull), 1.0);
  EXPECT_NE(MixSeed(1, 0), MixSeed(1, 1));
}

}  // namespace
}  // namespace ttfit::signal
