// The lash's describing function (models/elements/lash.hpp): the closed forms of the engaged
// fraction and the mean torque against brute-force quadrature of the time law over one cycle,
// the mean deflection that keeps the static mean torque, and the linearisation it gives
// (exactly linear while the amplitude stays on the engaged side and without backlash).
#include "models/elements/lash.hpp"
#include "models/assembly.hpp"
#include "models/describing.hpp"
#include "models/error.hpp"
#include "models/linear.hpp"
#include "models/model_loader.hpp"
#include "tests/lash_rig.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <cstdio>
#include <string>
#include <vector>

namespace ttfit::models {
namespace {

// First-harmonic stiffness and damping fractions and the mean torque of the time law
// (Lash::Evaluate without its limits: c = 0 for the spring part, and the damper's engaged
// weight from the same arcs) by the midpoint rule on n points of theta.
struct Quadrature {
  double stiffness_fraction = 0, damping_fraction = 0, mean_per_k = 0;
};
Quadrature Brute(double h, double p, double A, int n = 400000) {
  Quadrature q;
  const double k = 1.0;
  for (int i = 0; i < n; ++i) {
    const double th = (i + 0.5) * 2 * kPi / n;
    const double phi = p + A * std::sin(th);
    const double tau = Lash::Evaluate(k, 0.0, 2 * h, phi, 0.0).tau;
    const bool engaged = std::abs(phi) > h;
    q.stiffness_fraction += tau * std::sin(th);
    q.damping_fraction += engaged ? std::cos(th) * std::cos(th) : 0.0;
    q.mean_per_k += tau;
  }
  q.stiffness_fraction *= 2.0 / (n * k * A);  // (1 / (pi A)) int tau sin
  q.damping_fraction *= 2.0 / n;              // (1 / pi) int_engaged cos^2
  q.mean_per_k /= n;
  return q;
}

TEST(LashDescribingFunction, ClosedFormsMatchQuadratureOfTheTimeLaw) {
  const double h = 0.01;
  const struct {
    double p, A;
  } cases[] = {{0.0, 0.005},  {0.0, 0.02},   {0.0, 0.3},   {0.015, 0.004}, {0.015, 0.01}, {0.015, 0.05},
               {-0.03, 0.025}, {0.004, 0.009}, {0.2, 0.1}, {-0.012, 0.5}};
  for (const auto& c : cases) {
    const Quadrature q = Brute(h, c.p, c.A);
    const double f = Lash::EngagedFraction(h, c.p, c.A);
    EXPECT_NEAR(f, q.stiffness_fraction, 1e-6) << "p " << c.p << " A " << c.A;
    // the damper's weight is an indicator of the engaged arcs: the midpoint rule's error is
    // up to one step per edge, 2 edges x 2 / n = 1e-5
    EXPECT_NEAR(f, q.damping_fraction, 1e-5) << "p " << c.p << " A " << c.A;
    EXPECT_NEAR(Lash::MeanTorquePerStiffness(h, c.p, c.A), q.mean_per_k, 1e-8) << "p " << c.p << " A " << c.A;
  }
  // the limits: inside the gap nothing, engaged over the whole cycle the spring itself
  EXPECT_EQ(Lash::EngagedFraction(h, 0.0, 0.009), 0.0);
  EXPECT_EQ(Lash::EngagedFraction(h, 0.05, 0.01), 1.0);
  EXPECT_NEAR(Lash::MeanTorquePerStiffness(h, 0.05, 0.01), 0.04, 1e-15);
  // without backlash the fraction is 1 at any mean and amplitude (g(u) + g(-u) = 1)
  for (double p : {0.0, 0.003, -0.2}) EXPECT_NEAR(Lash::EngagedFraction(0.0, p, 0.01), 1.0, 1e-14) << p;
}

TEST(LashDescribingFunction, MeanDeflectionKeepsTheMeanTorque) {
  const double k = 500, h = 0.01;
  // (0.2 Nm with A = 0.005 and A ~ h: a lightly loaded lash opening, where a Newton step on the
  // wrong slope stalls)
  for (double tau0 : {0.0, 0.2, 2.0, 10.0, -7.0, -0.05}) {
    for (double A : {0.001, 0.005, 0.0099, 0.01, 0.012, 0.03, 0.2}) {
      const double p = Lash::MeanDeflection(k, h, tau0, A);
      EXPECT_NEAR(k * Lash::MeanTorquePerStiffness(h, p, A), tau0, 1e-9 * (1 + std::abs(tau0))) << tau0 << " Nm, A " << A;
    }
  }
  // loaded, the vibration rectifies through the gap: the mean deflection falls towards the gap
  // as the amplitude grows (the far side's excursions carry part of the mean torque), while an
  // amplitude inside the engaged side leaves the static deflection h + tau0 / k
  EXPECT_NEAR(Lash::MeanDeflection(k, h, 10.0, 0.01), h + 10.0 / k, 1e-12);
  EXPECT_LT(Lash::MeanDeflection(k, h, 10.0, 0.2), h + 10.0 / k);
  EXPECT_EQ(Lash::MeanDeflection(k, h, 0.0, 0.05), 0.0);  // unloaded: centred
}

// J1 (excited) --lash k, c, b-- J2 --k2-- dyno (holds the speed); mean torque 10 Nm.
const char* const kRig = testing::kLashRig;

// The steady state under a mean torque: a lash in series is carried across its gap to the
// engaged side (h + tau / k, whatever the ratio of the gap to tau / k); one in parallel with a
// softer spring that holds the torque inside the gap stays there, carrying nothing.
TEST(LashSteadyState, MeanTorqueCarriesASeriesLashAcrossItsGapAndAParallelSpringHoldsItInside) {
  const auto rig = [](const std::string& parallel, const std::string& backlash) {
    return "model: lash_steady\n"
           "nodes:\n  J1: {inertia: 0.05 kg m^2}\n  J2: {inertia: 0.05 kg m^2}\n  dyno: {inertia: 1 kg m^2}\n"
           "elements:\n"
           "  gap: {type: lash, between: [J1, J2], stiffness: 9500 Nm/rad, damping: 0 Nm s/rad, backlash: " + backlash + "}\n" +
           parallel +
           "  shaft: {type: spring, between: [J2, dyno], stiffness: 50000 Nm/rad}\n"
           "  hold: {type: speed_source, node: dyno}\n"
           "excitation: {node: J1}\n"
           "operating: {speed_node: dyno}\n";
  };
  const Model series = LoadModelFromString(rig("", "3 deg"), "series.yaml");
  const double h = 1.5 * kDegToRad;
  for (double tau : {2.0, -2.0, 150.0}) {
    const Assembly a(*series.network, series.parameters.values(), {1000 * kRpmToRadPerS, tau, 0});
    EXPECT_NEAR(a.q0()[0] - a.q0()[1], (tau > 0 ? h : -h) + tau / 9500, 1e-12) << tau;
  }
  const Model parallel =
      LoadModelFromString(rig("  soft: {type: spring, between: [J1, J2], stiffness: 500 Nm/rad}\n", "3 deg"), "parallel.yaml");
  for (double tau : {5.0, -5.0, 20.0}) {  // 500 Nm/rad x 1.5 deg = 13.1 Nm: 5 Nm stays inside the gap, 20 Nm does not
    const Assembly a(*parallel.network, parallel.parameters.values(), {1000 * kRpmToRadPerS, tau, 0});
    const double rel = a.q0()[0] - a.q0()[1];
    const double expect = std::abs(tau) <= 500 * h ? tau / 500 : (tau > 0 ? 1 : -1) * (9500 * h + std::abs(tau)) / 10000;  // 500 rel + 9500 (rel - h) = tau
    EXPECT_NEAR(rel, expect, 1e-12) << tau;
  }
}

TEST(LashDescribingFunction, SmallAmplitudeOnTheEngagedSideIsTheLinearSpring) {
  const Model m = LoadModelFromString(kRig, "lash_rig.yaml");
  std::string spring = kRig;
  spring.replace(spring.find("{type: lash"), spring.find("\n", spring.find("{type: lash")) - spring.find("{type: lash"),
                 "{type: spring_damper, between: [J1, J2], stiffness: 500 Nm/rad, damping: 0.5 Nm s/rad}");
  const Model ms = LoadModelFromString(spring, "spring_rig.yaml");
  const std::vector<double> f = {4, 10, 14, 16, 20, 40};
  // 10 Nm mean: 0.02 rad into the engaged side; 0.05 Nm of excitation moves it < 0.001 rad
  const Assembly a(*m.network, m.parameters.values(), {1000 * kRpmToRadPerS, 10, 0.05});
  const Assembly as(*ms.network, ms.parameters.values(), {1000 * kRpmToRadPerS, 10, 0.05});
  const Ttfrf t = ComputeTtfrf(a, f), ts = ComputeTtfrf(as, f);
  for (size_t i = 0; i < f.size(); ++i) EXPECT_NEAR(t.magnitude[i], ts.magnitude[i], 1e-9 * ts.magnitude[i]) << f[i];
  // played as records of three tones the sum stays engaged too (Element::SampledLawIsLinear):
  // the multi-tone form is the spring's exactly, as the sampled law would be
  const std::vector<ToneRecord> recs{{{4, 14, 20}, {0.3, 2.0, 4.1}}, {{10, 16, 40}, {1.0, 5.5, 0.2}}};
  const Ttfrf tm = ComputeTtfrf(a, f, recs);
  for (size_t i = 0; i < f.size(); ++i) EXPECT_NEAR(tm.magnitude[i], ts.magnitude[i], 1e-9 * ts.magnitude[i]) << f[i];
}

// The lash's sampled law (Lash::SampledTorque through SampledLawCoefficients, the multi-tone
// records' form): with one tone it is the closed-form describing function above, k F on the
// angle and c F on the speed with F at the mean deflection that keeps the static mean torque,
// loaded (on either side) and unloaded, opening little or much; to 1e-5 of k A (the kinks at
// the gap's edges make the sampling second order).
TEST(LashMultiTone, SampledLawOfOneToneIsTheClosedForm) {
  const double k = 500, c = 0.5, b = 2 * kDegToRad, h = 0.5 * b;
  const std::vector<double> p{k, c, b};
  const Lash lash("gap", {0, 1}, 0, 1, 2);
  const double df = 2.0;
  const std::vector<int> n{3};  // 6 Hz
  const double w = 2 * kPi * df * n[0];
  for (double tau0 : {10.0, -4.0, 0.0}) {
    ElementState s;
    s.p = p.data();
    s.phi = LocalVector::Zero(2);
    s.phi[0] = tau0 == 0 ? 0.3 * h : (tau0 > 0 ? h + tau0 / k : -h + tau0 / k);  // the static angle
    s.w = LocalVector::Zero(2);
    s.mean_w = LocalVector::Zero(2);
    const SampledLaw law = [&](std::span<const double> x, std::span<const double> v, std::span<double> tau) {
      lash.SampledTorque(s, x, v, tau);
    };
    for (double A : {0.3 * h, 0.9 * h, 2.0 * h, 10.0 * h}) {
      const std::complex<double> Z = std::polar(A * w, 0.7);  // the describing speed; angle Z / (i w)
      std::vector<std::complex<double>> F(1);
      SampledLawCoefficients(law, n, std::span<const std::complex<double>>(&Z, 1), df, F);
      const double f = Lash::EngagedFraction(h, Lash::MeanDeflection(k, h, tau0, A), A);
      const std::complex<double> expect = k * f * Z / std::complex<double>(0.0, w) + c * f * Z;
      EXPECT_NEAR(std::abs(F[0] - expect), 0.0, 1e-5 * k * A) << "tau0 " << tau0 << " Nm, A/h " << A / h << ": F " << F[0]
                                                              << ", closed form " << expect;
    }
  }
}

// Two tones on an unloaded lash (centred): the sampled coefficients at both tones against a
// midpoint sum of the dead zone over the common period on 4e6 points (the damping's step at the
// edges makes the midpoint rule first order: 4e6 points put its error near 1e-6), and the
// intermodulation line 2 f1 + f2 the harmonic balance may carry, which one tone alone lacks.
TEST(LashMultiTone, TwoTonesMatchBruteForceAndMakeIntermodulation) {
  const double k = 500, c = 0.5, b = 2 * kDegToRad, h = 0.5 * b;
  const std::vector<double> p{k, c, b};
  const Lash lash("gap", {0, 1}, 0, 1, 2);
  ElementState s;
  s.p = p.data();
  s.phi = LocalVector::Zero(2);
  s.w = LocalVector::Zero(2);
  s.mean_w = LocalVector::Zero(2);
  const SampledLaw law = [&](std::span<const double> x, std::span<const double> v, std::span<double> tau) {
    lash.SampledTorque(s, x, v, tau);
  };
  const double df = 0.5;
  const std::vector<int> n{12, 26, 50};  // 6 and 13 Hz, and 2 x 6 + 13 = 25 Hz (no excitation there)
  const std::vector<std::complex<double>> Z{std::polar(2.0 * h * 2 * kPi * 6, 0.3), std::polar(1.2 * h * 2 * kPi * 13, -1.1),
                                            0.0};
  std::vector<std::complex<double>> F(3);
  SampledLawCoefficients(law, n, Z, df, F);
  const int N = 4000000;
  std::vector<std::complex<double>> brute(3, 0.0);
  for (int j = 0; j < N; ++j) {
    const double th = (j + 0.5) * 2 * kPi / N;
    double x = 0, v = 0;
    for (size_t q = 0; q < n.size(); ++q) {
      const std::complex<double> e = std::polar(1.0, n[q] * th);
      x += (Z[q] / std::complex<double>(0.0, 2 * kPi * df * n[q]) * e).real();
      v += (Z[q] * e).real();
    }
    const double tau = x > h ? k * (x - h) + c * v : x < -h ? k * (x + h) + c * v : 0.0;
    for (size_t q = 0; q < n.size(); ++q) brute[q] += tau * std::polar(2.0 / N, -n[q] * th);
  }
  const double kA = k * 2.0 * h;
  // The default grid (4096 points here, 82 per period of the 25 Hz line) within 1e-4 of k A, and
  // second order: four times the points cut every error at least eightfold (the angle is linear
  // between samples; the law is integrated exactly there)
  const int N0 = SampledLawSamples(50);
  std::vector<std::complex<double>> fine;
  SampledLawSpectrum(law, n, Z, df, 4 * N0, fine);
  for (size_t q = 0; q < n.size(); ++q) {
    EXPECT_NEAR(std::abs(F[q] - brute[q]), 0.0, 1e-4 * kA) << n[q] * df << " Hz: " << F[q] << " vs " << brute[q];
    std::printf("  %4.1f Hz: error %.2g of k A (default grid), %.2g (4 x the points)\n", n[q] * df,
                std::abs(F[q] - brute[q]) / kA,
                std::abs(fine[static_cast<size_t>(n[q])] * (2.0 / (4 * N0)) - brute[q]) / kA);
    const double e4 = std::abs(fine[static_cast<size_t>(n[q])] * (2.0 / (4 * N0)) - brute[q]);
    EXPECT_LT(e4, std::abs(F[q] - brute[q]) / 8 + 1e-7 * kA) << n[q] * df << " Hz";
  }
  EXPECT_GT(std::abs(F[2]), 0.01 * kA) << "the dead zone mixes the tones: 2 f1 + f2 carries torque";
}

TEST(LashDescribingFunction, LargeAmplitudeSoftensTheMode) {
  const Model m = LoadModelFromString(kRig, "lash_rig.yaml");
  const std::vector<double> f = LinearFrequencies(8, 20, 241);
  const Assembly small(*m.network, m.parameters.values(), {1000 * kRpmToRadPerS, 10, 0.05});
  const Assembly large(*m.network, m.parameters.values(), {1000 * kRpmToRadPerS, 10, 3});
  // the engaged mode: 15.11 Hz (J1, J2 = 0.05 kg m^2 on 500 and 5000 Nm/rad, the dyno held:
  // 0.05 w^2 = 3000 - sqrt(3000^2 - 2.5e6)); with 3 Nm the lash opens over part of each cycle
  // near it, the link softens and the peak moves down
  auto peak = [&](const Assembly& a) {
    const Ttfrf t = ComputeTtfrf(a, f);
    return f[static_cast<size_t>(std::max_element(t.magnitude.begin(), t.magnitude.end()) - t.magnitude.begin())];
  };
  const double f_small = peak(small), f_large = peak(large);
  EXPECT_NEAR(f_small, 15.11, 0.1);  // the 0.05 Hz grid, the damping's shift
  EXPECT_LT(f_large, f_small - 0.5);
}

}  // namespace
}  // namespace ttfit::models
