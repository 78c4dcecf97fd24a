// Multiple-input describing function of tanh(v / w_s): TanhToneCoefficients against the
// single-tone closed form and against brute-force trapezoidal sums fine enough to be exact.
#include "models/describing.hpp"
#include "models/elements/friction.hpp"
#include "models/error.hpp"
#include "models/units.hpp"

#include <gtest/gtest.h>
#include <fmt/core.h>

#include <cmath>
#include <complex>
#include <random>
#include <vector>

namespace ttfit::models {
namespace {

using cd = std::complex<double>;

// Reference: the trapezoidal rule on a grid resolving the narrowest tanh transition w_s / |v'|
// by 40 points (its error is ~exp(-40 pi / 2), far below the tolerances here).
std::vector<cd> Reference(const std::vector<int>& n, const std::vector<cd>& Z, double ws) {
  double S = 0;
  int nmax = 0;
  for (size_t k = 0; k < n.size(); ++k) S += n[k] * std::abs(Z[k]) / ws, nmax = std::max(nmax, n[k]);
  const int N = static_cast<int>(std::max(64.0 * nmax, 40.0 * S));
  std::vector<cd> phi(n.size());
  TanhToneCoefficientsSampled(n, Z, ws, N, phi);
  return phi;
}

double MaxError(const std::vector<cd>& a, const std::vector<cd>& b) {
  double e = 0, scale = 0;
  for (size_t k = 0; k < a.size(); ++k) e = std::max(e, std::abs(a[k] - b[k])), scale = std::max(scale, std::abs(b[k]));
  return e / scale;
}

TEST(Describing, OneToneEqualsTheSingleToneDescribingFunction) {
  // Phi / Z = (4 / (pi |Z|)) g(|Z| / w_s) for one tone, at any harmonic number and phase.
  for (double a : {1e-3, 0.3, 1.0, 2.5, 7.0, 30.0, 300.0, 3e4}) {
    for (int n : {1, 7, 120}) {
      const double ws = 0.05;
      const cd Z = std::polar(a * ws, 0.7);
      std::vector<cd> phi(1);
      TanhToneCoefficients(std::vector<int>{n}, std::vector<cd>{Z}, ws, phi);
      const cd gain = phi[0] / Z;
      const double expect = TanhFrictionDescribingDamping(1.0, ws, a * ws);
      EXPECT_NEAR(gain.real(), expect, 1e-9 * expect) << "a = " << a << ", n = " << n;
      EXPECT_NEAR(gain.imag(), 0.0, 1e-9 * expect) << "a = " << a << ", n = " << n;
    }
  }
}

TEST(Describing, ThreeTonesAgreeWithABruteForceAverage) {
  // Tri-tone records as the plans play them (harmonic numbers of a 0.1-0.5 Hz grid), amplitudes
  // from stuck (|v| << w_s) to fully sliding (|v| ~ 1000 w_s), random phases.
  std::mt19937_64 rng(12345);
  std::uniform_real_distribution<double> ph(0, 2 * kPi), la(-3, 3);
  const std::vector<std::vector<int>> sets = {{2, 15, 41}, {10, 58, 146}, {41, 82, 123}, {3, 9, 27}, {17, 95, 200}};
  double worst = 0;
  for (const auto& n : sets) {
    for (int trial = 0; trial < 12; ++trial) {
      const double ws = 0.05;
      std::vector<cd> Z(3);
      for (auto& z : Z) z = std::polar(ws * std::pow(10.0, la(rng)), ph(rng));
      std::vector<cd> phi(3);
      TanhToneCoefficients(n, Z, ws, phi);
      const auto ref = Reference(n, Z, ws);
      const double e = MaxError(phi, ref);
      worst = std::max(worst, e);
      EXPECT_LT(e, 1e-7) << fmt::format("n = {},{},{}; |Z|/ws = {:.3g},{:.3g},{:.3g}", n[0], n[1], n[2],
                                        std::abs(Z[0]) / ws, std::abs(Z[1]) / ws, std::abs(Z[2]) / ws);
    }
  }
  std::printf("worst relative error against the brute-force average: %.2e\n", worst);
}

TEST(Describing, ManyComponentsByFftAgreeWithTheBruteForceAverage) {
  // Harmonic balance passes the tones with their harmonics and products (>= 6 components: the
  // FFT path of the trapezoidal rule).
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> ph(0, 2 * kPi), la(-2, 1.5);
  const std::vector<int> n = {21, 63, 105, 147, 170, 42, 84, 200, 233};
  for (int trial = 0; trial < 6; ++trial) {
    std::vector<cd> Z(n.size());
    for (size_t k = 0; k < n.size(); ++k) Z[k] = std::polar(0.05 * std::pow(10.0, la(rng)) / (k < 3 ? 1.0 : 10.0), ph(rng));
    std::vector<cd> phi(n.size());
    TanhToneCoefficients(n, Z, 0.05, phi);
    EXPECT_LT(MaxError(phi, Reference(n, Z, 0.05)), 1e-7) << trial;
  }
}

TEST(Describing, CommensurateTonesInteractThroughTheirPhases) {
  // f_3 = 3 f_1: the third harmonic of the strong tone 1 lands on tone 3, so tone 3's response
  // depends on the phase between them (a square wave of tone 1 holds -1/3 of it at 3 f_1).
  const double ws = 1e-3;
  const std::vector<int> n = {5, 15};
  std::vector<cd> phi_a(2), phi_b(2);
  TanhToneCoefficients(n, std::vector<cd>{1.0, 0.01}, ws, phi_a);
  TanhToneCoefficients(n, std::vector<cd>{1.0, cd(0.0, 0.01)}, ws, phi_b);
  // Relay with a dominant tone: Phi_3 ~ -(4 / (3 pi)) e^{i 3 arg Z_1} + small-signal part.
  EXPECT_NEAR(phi_a[1].real(), -4.0 / (3.0 * kPi), 0.02);
  EXPECT_GT(std::abs(phi_a[1] - phi_b[1]), 0.005);
  // Incommensurate-like tones (no low-order relation) do not show it.
  const std::vector<int> m = {5, 16};
  TanhToneCoefficients(m, std::vector<cd>{1.0, 0.01}, ws, phi_a);
  TanhToneCoefficients(m, std::vector<cd>{1.0, cd(0.0, 0.01)}, ws, phi_b);
  EXPECT_NEAR(std::abs(phi_a[1] / 0.01), std::abs(phi_b[1] / cd(0.0, 0.01)), 1e-3 * std::abs(phi_a[1] / 0.01));
}

// The coefficients and slopes of one sampling (the Newton steps of the multi-tone balances):
// Phi against the brute-force average; and the derivative of Phi_k with respect to Re and Im of Z_l from
// S_{n_k -+ n_l} (as models/linear.cpp assembles it) against central differences of
// TanhToneCoefficients, at amplitudes where the trapezoidal rule applies (|v| / w_s up to 10).
TEST(Describing, SlopeCoefficientsGiveTheJacobianOfPhi) {
  const std::vector<int> n = {20, 90, 180, 37};
  for (double A : {0.3, 3.0, 10.0}) {
    const std::vector<cd> Z = {std::polar(A, 0.3), std::polar(0.4 * A, 1.1), std::polar(0.2 * A, 2.0), std::polar(0.1 * A, -0.7)};
    const double ws = 1.0;
    std::vector<cd> phi(n.size()), S;
    TanhToneCoefficientsAndSlopes(n, Z, ws, phi, S);
    EXPECT_LT(MaxError(phi, Reference(n, Z, ws)), 1e-7) << A;  // TanhToneCoefficients' accuracy
    ASSERT_EQ(S.size(), 2u * 180 + 1);
    auto Sm = [&](int m) { return m >= 0 ? S[static_cast<size_t>(m)] : std::conj(S[static_cast<size_t>(-m)]); };
    double err = 0, scale = 0;
    for (size_t l = 0; l < n.size(); ++l) {
      for (int part = 0; part < 2; ++part) {  // d/d Re Z_l, d/d Im Z_l
        const double h = 1e-6 * A;
        std::vector<cd> zp = Z, zm = Z, pp(n.size()), pm(n.size());
        const cd step = part == 0 ? cd(h, 0.0) : cd(0.0, h);
        zp[l] += step;
        zm[l] -= step;
        TanhToneCoefficients(n, zp, ws, pp);
        TanhToneCoefficients(n, zm, ws, pm);
        for (size_t k = 0; k < n.size(); ++k) {
          const cd a = Sm(n[k] - n[l]), b = Sm(n[k] + n[l]);
          const cd analytic = part == 0 ? (a + b) / (2.0 * ws) : cd(0.0, 1.0) * (a - b) / (2.0 * ws);
          const cd fd = (pp[k] - pm[k]) / (2.0 * h);
          err = std::max(err, std::abs(analytic - fd));
          scale = std::max(scale, std::abs(fd));
        }
      }
    }
    EXPECT_LT(err / scale, 1e-6) << "|v|/w_s = " << A;
  }
}

TEST(Describing, RejectsBadArguments) {
  std::vector<cd> phi(1);
  EXPECT_THROW(TanhToneCoefficients(std::vector<int>{0}, std::vector<cd>{1.0}, 0.1, phi), std::invalid_argument);
  EXPECT_THROW(TanhToneCoefficients(std::vector<int>{1}, std::vector<cd>{1.0}, 0.0, phi), std::invalid_argument);
  EXPECT_THROW(TanhToneCoefficients(std::vector<int>{1, 2}, std::vector<cd>{1.0}, 0.1, phi), std::invalid_argument);
  // A diverged linear solve must not read as zero friction torque.
  std::vector<cd> phi2(2);
  EXPECT_THROW(TanhToneCoefficients(std::vector<int>{3, 5}, std::vector<cd>{1.0, cd(std::nan(""), 0.0)}, 0.1, phi2),
               ComputationError);
}

}  // namespace
}  // namespace ttfit::models
