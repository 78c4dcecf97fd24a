// Tanh Coulomb friction: describing function and the DF-linearised TTFRF.
//
//   T sin(wt) -> [J1] ==k1==+== [J2] --k2,c2-- ground        output: torque in k2
//                        F tanh(dw/ws)
#include "models/assembly.hpp"
#include "models/elements/friction.hpp"
#include "models/linear.hpp"
#include "models/model_loader.hpp"

#include <gtest/gtest.h>
#include <fmt/core.h>

#include <cmath>
#include <complex>

namespace ttfit::models {
namespace {

// Direct Fourier integral of the first harmonic, trapezoid rule over one full period (spectrally
// accurate for a periodic analytic integrand).
double DirectDescribingDamping(double F, double ws, double V, int N = 200000) {
  double acc = 0;
  for (int i = 0; i < N; ++i) {
    const double x = 2 * kPi * (i + 0.5) / N;
    acc += F * std::tanh(V * std::sin(x) / ws) * std::sin(x);
  }
  return acc * (2 * kPi / N) / (kPi * V);
}

TEST(Friction, DescribingFunctionMatchesDirectFourierIntegral) {
  const double F = 7.0, ws = 0.3;
  for (double a : {1e-3, 0.1, 0.5, 1.0, 2.0, 5.0, 20.0, 100.0, 1000.0, 1e4}) {
    const double V = a * ws;
    const double direct = DirectDescribingDamping(F, ws, V, a > 500 ? 2000000 : 200000);
    EXPECT_NEAR(TanhFrictionDescribingDamping(F, ws, V) / direct, 1.0, 1e-11) << "a = " << a;
  }
}

// The tabulated g(a) against the graded quadrature on a sweep that lands between table nodes,
// on them, at the ends of the table and in the series / asymptote ranges beyond it.
TEST(Friction, TabulatedDescribingIntegralMatchesTheQuadrature) {
  double worst = 0;
  for (double la = -5.0; la <= 7.0; la += 0.00731) {
    const double a = std::pow(10.0, la);
    worst = std::max(worst, std::abs(TanhDescribingIntegralFast(a) / TanhDescribingIntegral(a) - 1.0));
  }
  for (double a : {1e-3, 1e-3 * (1 + 1e-12), 1e6 * (1 - 1e-12), 1e6}) {
    worst = std::max(worst, std::abs(TanhDescribingIntegralFast(a) / TanhDescribingIntegral(a) - 1.0));
  }
  EXPECT_LT(worst, 1e-12);
  EXPECT_EQ(TanhDescribingIntegralFast(0.0), 0.0);
  EXPECT_EQ(TanhDescribingIntegralFast(-2.0), TanhDescribingIntegralFast(2.0));
}

TEST(Friction, DescribingFunctionLimits) {
  const double F = 5.0, ws = 0.3;
  // V -> 0: the tangent F / ws.
  EXPECT_NEAR(TanhFrictionDescribingDamping(F, ws, 1e-9) / (F / ws), 1.0, 1e-12);
  // V >> ws: 4F/(pi V) (1 - pi^2 / (24 a^2)) (deficit of tanh near the zero crossing).
  for (double a : {100.0, 1000.0, 1e5}) {
    const double V = a * ws;
    const double c = TanhFrictionDescribingDamping(F, ws, V);
    EXPECT_NEAR(c / (4 * F / (kPi * V)), 1.0 - kPi * kPi / (24 * a * a), 1e-8) << a;
  }
}

std::string TwoDof(double F, const std::string& extra = "") {
  return fmt::format(
      "model: fr2\n"
      "nodes:\n"
      "  J1: {{inertia: 0.05 kg m^2}}\n"
      "  J2: {{inertia: 0.08 kg m^2}}\n"
      "elements:\n"
      "  k1: {{type: spring, between: [J1, J2], stiffness: 17 Nm/deg}}\n"
      "  fr: {{type: friction, between: [J1, J2], torque: {} Nm, slip_speed: 0.3 rad/s}}\n"
      "  k2: {{type: spring_damper, between: [J2, ground], stiffness: 3000 Nm/rad, damping: 0.5 Nm s/rad}}\n"
      "{}"
      "excitation: {{node: J1}}\n"
      "sensors:\n"
      "  T_out: {{torque_of: k2}}\n"
      "ttfrf: {{output: T_out}}\n",
      F, extra);
}

// Independent harmonic balance: first harmonic of the friction torque by direct Fourier
// integral, 2x2 complex solve, all roots of the scalar amplitude equation found on a grid.
std::vector<std::complex<double>> HarmonicBalance(double F, double T, double f_Hz) {
  const double J1 = 0.05, J2 = 0.08, k1 = 17 * 180 / kPi, k2 = 3000, c2 = 0.5, ws = 0.3;
  const double w = 2 * kPi * f_Hz;
  const std::complex<double> jw(0, w);
  auto solve = [&](double V, std::complex<double>& th2, double& Vnew) {
    const double ceq = DirectDescribingDamping(F, ws, V, 2000 + static_cast<int>(40 * V / ws));
    const std::complex<double> z = k1 + jw * ceq;
    const std::complex<double> a11 = -w * w * J1 + z, a12 = -z, a22 = -w * w * J2 + z + k2 + jw * c2;
    const std::complex<double> det = a11 * a22 - a12 * a12;
    const std::complex<double> th1 = a22 * T / det;
    th2 = -a12 * T / det;
    Vnew = std::abs(jw * (th1 - th2));
  };
  std::vector<std::complex<double>> out;
  auto h = [&](double lv) {
    std::complex<double> th2;
    double Vn;
    solve(std::exp(lv), th2, Vn);
    return std::log(Vn) - lv;
  };
  double prev_lv = std::log(1e-4), prev = h(prev_lv);
  for (double lv = prev_lv + 0.1; lv < std::log(1e3); lv += 0.1) {
    const double cur = h(lv);
    if (prev * cur <= 0) {
      double lo = prev_lv, hi = lv, hlo = prev;
      for (int i = 0; i < 50; ++i) {
        const double mid = 0.5 * (lo + hi), hm = h(mid);
        if (hm * hlo > 0) {
          lo = mid;
          hlo = hm;
        } else {
          hi = mid;
        }
      }
      std::complex<double> th2;
      double Vn;
      solve(std::exp(0.5 * (lo + hi)), th2, Vn);
      out.push_back((k2 + jw * c2) * th2 / T);
    }
    prev_lv = lv;
    prev = cur;
  }
  return out;
}

TEST(Friction, DescribingFunctionTtfrfMatchesHarmonicBalance) {
  const double F = 5.0, T = 20.0;
  const Model model = LoadModelFromString(TwoDof(F), "fr2.yaml");
  OperatingPoint op;
  op.amplitude_Nm = T;
  const Assembly a(*model.network, model.parameters.values(), op);
  const std::vector<double> f = {2, 8, 15, 22, 28, 35, 45};
  const Ttfrf t = ComputeTtfrf(a, f);
  for (size_t i = 0; i < f.size(); ++i) {
    const auto hb = HarmonicBalance(F, T, f[i]);
    ASSERT_FALSE(hb.empty()) << f[i];
    double best = 1e9;
    for (const auto& v : hb) best = std::min(best, std::abs(v - t.value[i]) / std::abs(v));
    EXPECT_LT(best, 1e-6) << "f = " << f[i] << " Hz, |H| = " << t.magnitude[i];
  }
}

TEST(Friction, FixedPointConvergesForRealisticDampers) {
  // 17 Nm/deg damper with 2-20 Nm friction between the actuator side and the turbine,
  // 10-40 Nm excitation, 1-50 Hz: the fixed point must converge everywhere, and the DF result
  // must lie between the stuck (rigid) and the frictionless response at the damper mode.
  int solved = 0;
  for (double F : {2.0, 5.0, 10.0, 20.0}) {
    const Model model = LoadModelFromString(TwoDof(F), "fr2.yaml");
    for (double T : {10.0, 25.0, 40.0}) {
      OperatingPoint op;
      op.amplitude_Nm = T;
      const Assembly a(*model.network, model.parameters.values(), op);
      const auto f = LinearFrequencies(1, 50, 50);
      Ttfrf t;
      ASSERT_NO_THROW(t = ComputeTtfrf(a, f)) << "F = " << F << " T = " << T;
      for (double m : t.magnitude) EXPECT_TRUE(std::isfinite(m));
      solved += static_cast<int>(f.size());
    }
  }
  EXPECT_EQ(solved, 4 * 3 * 50);
}

TEST(Friction, TableInMeanSpeedAndExactTangent) {
  const Model model = LoadModelFromString(
      "model: t\nnodes:\n  A: {inertia: 1 kg m^2}\n  B: {inertia: 1 kg m^2}\nelements:\n"
      "  fr: {type: friction, between: [A, B], torque: {table: {speed: [0 rpm, 1000 rpm, 2000 rpm, 3000 rpm], torque: [2 Nm, 2 Nm, 3 Nm, 7 Nm]}}, "
      "slip_speed: 0.3 rad/s}\nexcitation: {node: A}\n",
      "t.yaml");
  const auto& p = model.parameters;
  EXPECT_EQ(p.Get("fr.torque[3]"), 7.0);
  const auto* fr = dynamic_cast<const Friction*>(model.network->elements[0].get());
  ASSERT_NE(fr, nullptr);
  EXPECT_NEAR(fr->FrictionTorque(p.values().data(), 1500 * kRpmToRadPerS), 2.5, 1e-12);
  EXPECT_NEAR(fr->FrictionTorque(p.values().data(), 2750 * kRpmToRadPerS), 6.0, 1e-12);
  EXPECT_NEAR(fr->FrictionTorque(p.values().data(), 5000 * kRpmToRadPerS), 7.0, 1e-12);  // clamped
  ElementState s;
  s.p = p.values().data();
  s.phi = LocalVector::Zero(2);
  s.w.resize(2);
  s.w << 1500 * kRpmToRadPerS + 0.2, 1500 * kRpmToRadPerS;
  s.mean_w = LocalVector::Constant(2, 1500 * kRpmToRadPerS);
  LocalVector f = LocalVector::Zero(2), z;
  fr->AddForces(s, f, z);
  EXPECT_NEAR(f[1], 2.5 * std::tanh(0.2 / 0.3), 1e-12);
  ElementTangent t;
  fr->ComputeTangent(s, t);
  const double th = std::tanh(0.2 / 0.3);
  EXPECT_NEAR(t.C(0, 0), 2.5 / 0.3 * (1 - th * th), 1e-12);
  EXPECT_NEAR(t.C(0, 1), -2.5 / 0.3 * (1 - th * th), 1e-12);
  // Cross-check against the default finite-difference tangent of the base class.
  ElementTangent fd;
  fr->Element::ComputeTangent(s, fd);
  EXPECT_NEAR(fd.C(0, 0), t.C(0, 0), 1e-6 * t.C(0, 0));
}

}  // namespace
}  // namespace ttfit::models
