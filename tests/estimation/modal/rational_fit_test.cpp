// Local rational 2nd-order fit: exact model for both SDOF forms, so on clean data it must
// recover the TRUE fn and zeta (not the biased half-power values) at every zeta of Tables
// 3.4-3.8; with noise its standard errors must match the scatter of repeated estimates.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "estimation/modal/modal.hpp"
#include "frf_fixtures.hpp"

namespace ttfit::modal {
namespace {

using testing::DissertationTones;
using testing::Mag;
using testing::PhaseDeg;
using testing::Sdof;
using testing::Transmissibility;

TEST(RationalFit, RecoversTrueFnAndZetaWithin1Percent) {
  const auto f = DissertationTones();
  for (bool tr : {false, true}) {
    for (double fn : {9.85, 10.88, 12.28, 4.75}) {
      for (double z : {0.03, 0.05, 0.1, 0.2, 0.3, 0.5}) {
        if (fn < 8 && z < 0.1) continue;  // 1 Hz tones cannot start a 0.3 Hz-wide peak
        auto h = [&](double x) { return tr ? Transmissibility(x, fn, z) : Sdof(x, fn, z); };
        const auto m = Mag(f, h);
        const auto p = PhaseDeg(f, h);
        for (bool with_phase : {false, true}) {
          const auto r = with_phase ? ComputeRationalFit({f, m, p}) : ComputeRationalFit({f, m});
          ASSERT_TRUE(r.converged) << r.message;
          EXPECT_EQ(r.used_phase, with_phase);
          // measured: |error| < 1e-6 relative for every case (the model is exact)
          EXPECT_NEAR(r.fn_Hz / fn, 1.0, 0.01) << tr << " " << fn << " " << z << " " << with_phase;
          EXPECT_NEAR(r.zeta / z, 1.0, 0.01) << tr << " " << fn << " " << z << " " << with_phase;
          EXPECT_LT(r.rms_residual, 1e-6);
        }
      }
    }
  }
}

TEST(RationalFit, OppositePhaseConventionIsDetected) {
  const auto f = DissertationTones();
  auto h = [](double x) { return std::conj(Sdof(x, 9.85, 0.08)); };
  const auto r = ComputeRationalFit({f, Mag(f, h), PhaseDeg(f, h)});
  EXPECT_TRUE(r.phase_conjugated);
  EXPECT_NEAR(r.zeta, 0.08, 1e-6);
}

// 1 % multiplicative magnitude noise (and 0.5 deg phase noise): the reported standard errors
// s^2 (J^T J)^-1 must describe the scatter of 300 repeated fits. Accept a ratio 0.75..1.33
// (the standard deviation of 300 samples is itself known to ~4 %, and linearisation adds a
// few per cent).
TEST(RationalFit, StandardErrorsMatchMonteCarloScatter) {
  const auto f = DissertationTones();
  for (bool with_phase : {false, true}) {
    std::mt19937 rng(12345);
    std::normal_distribution<double> n01(0.0, 1.0);
    const int runs = 300;
    double s_fn = 0, s2_fn = 0, s_z = 0, s2_z = 0, se_fn = 0, se_z = 0;
    for (int k = 0; k < runs; ++k) {
      std::vector<double> m, p;
      for (double x : f) {
        const auto h = Transmissibility(x, 10.65, 0.113);
        m.push_back(std::abs(h) * (1 + 0.01 * n01(rng)));
        p.push_back(std::arg(h) * 180 / M_PI + 0.5 * n01(rng));
      }
      const auto r = with_phase ? ComputeRationalFit({f, m, p}) : ComputeRationalFit({f, m});
      ASSERT_TRUE(r.converged) << r.message;
      s_fn += r.fn_Hz; s2_fn += r.fn_Hz * r.fn_Hz;
      s_z += r.zeta; s2_z += r.zeta * r.zeta;
      se_fn += r.fn_std_error_Hz; se_z += r.zeta_std_error;
    }
    const double mfn = s_fn / runs, mz = s_z / runs;
    const double sd_fn = std::sqrt(s2_fn / runs - mfn * mfn), sd_z = std::sqrt(s2_z / runs - mz * mz);
    EXPECT_NEAR(mfn / 10.65, 1.0, 0.002);
    EXPECT_NEAR(mz / 0.113, 1.0, 0.01);
    const double ratio_fn = (se_fn / runs) / sd_fn, ratio_z = (se_z / runs) / sd_z;
    EXPECT_GT(ratio_fn, 0.75) << with_phase;
    EXPECT_LT(ratio_fn, 1.33) << with_phase;
    EXPECT_GT(ratio_z, 0.75) << with_phase;
    EXPECT_LT(ratio_z, 1.33) << with_phase;
    RecordProperty(with_phase ? "se_ratio_fn_phase" : "se_ratio_fn_mag", std::to_string(ratio_fn));
    RecordProperty(with_phase ? "se_ratio_zeta_phase" : "se_ratio_zeta_mag", std::to_string(ratio_z));
    std::printf("%s: mean fn %.5f zeta %.5f; SE/scatter fn %.3f zeta %.3f\n",
                with_phase ? "complex" : "magnitude", mfn, mz, ratio_fn, ratio_z);
  }
}

TEST(RationalFit, ExplicitBandAndTooFewTones) {
  const auto f = DissertationTones();
  const auto m = Mag(f, [](double x) { return Sdof(x, 9.85, 0.05); });
  RationalFitOptions o;
  o.band = FrequencyBand{9.0, 10.6};
  const auto r = ComputeRationalFit({f, m}, o);
  EXPECT_NEAR(r.zeta, 0.05, 1e-6);
  EXPECT_GE(r.window.lo_Hz, 9.0);
  EXPECT_LE(r.window.hi_Hz, 10.6);
  o.band = FrequencyBand{9.7, 10.1};  // three tones: 9.8, 10.0 (and 9.99...) < 6 needed
  try {
    ComputeRationalFit({f, m}, o);
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "ComputeRationalFit: band [9.7, 10.1] Hz holds 2 tones, need at least 6");
  }
}

}  // namespace
}  // namespace ttfit::modal
