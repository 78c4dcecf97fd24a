// Centrifugal pendulum absorber on a spinning rotor.
//
//   T_in sin(wt) -> [J_in] --k1 (T_in)-- [J_h + CPA] --k2 (T_out)-- [J_out]     (free-free, spinning)
//                                         psi: m r^2 psi'' + c psi' + m R r W^2 psi = -m (r^2 + R r) theta_h''
//
// The host is blocked when the pendulum resonates, w = n W with n = sqrt(R/r): T_out -> 0, an
// anti-resonance of T_out/T_in at order n (frequency n * rpm / 60).
#include "models/assembly.hpp"
#include "models/elements/cpa.hpp"
#include "models/linear.hpp"
#include "models/model_loader.hpp"

#include <gtest/gtest.h>
#include <fmt/core.h>

#include <cmath>

namespace ttfit::models {
namespace {

std::string Rotor(const std::string& tuning, const std::string& extra = "") {
  return fmt::format(
      "model: cpa_rotor\n"
      "nodes:\n"
      "  J_in: {{inertia: 0.05 kg m^2}}\n"
      "  J_h: {{inertia: 0.04 kg m^2}}\n"
      "  J_out: {{inertia: 0.06 kg m^2}}\n"
      "elements:\n"
      "  k1: {{type: spring, between: [J_in, J_h], stiffness: 20000 Nm/rad}}\n"
      "  k2: {{type: spring, between: [J_h, J_out], stiffness: 15000 Nm/rad}}\n"
      "  cpa: {{type: cpa, host: J_h, mass: 1.2 kg, pivot_radius: 80 mm, {}, damping: 0.0003 Nm s/rad, count: 4{}}}\n"
      "excitation: {{node: J_in}}\n"
      "sensors:\n"
      "  T_in: {{torque_of: k1}}\n"
      "  T_out: {{torque_of: k2}}\n"
      "ttfrf: {{output: T_out, input: T_in}}\n"
      "operating: {{speed_node: J_h}}\n",
      tuning, extra);
}

// Frequency of the minimum of |TTFRF| in [lo, hi] Hz (golden section on a unimodal dip).
double AntiResonance(const Assembly& a, double lo, double hi) {
  auto mag = [&](double f) {
    const std::vector<double> fv = {f};
    return ComputeTtfrf(a, fv).magnitude[0];
  };
  const double g = (std::sqrt(5.0) - 1) / 2;
  double x1 = hi - g * (hi - lo), x2 = lo + g * (hi - lo), f1 = mag(x1), f2 = mag(x2);
  for (int i = 0; i < 80; ++i) {
    if (f1 < f2) {
      hi = x2; x2 = x1; f2 = f1; x1 = hi - g * (hi - lo); f1 = mag(x1);
    } else {
      lo = x1; x1 = x2; f1 = f2; x2 = lo + g * (hi - lo); f2 = mag(x2);
    }
  }
  return 0.5 * (lo + hi);
}

TEST(Cpa, AntiResonanceAtOrderSqrtROverR) {
  const Model model = LoadModelFromString(Rotor("arm: 20 mm"), "cpa.yaml");
  for (double rpm : {1200.0, 2000.0}) {
    OperatingPoint op;
    op.speed_rad_s = rpm * kRpmToRadPerS;
    op.amplitude_Nm = 20;
    const Assembly a(*model.network, model.parameters.values(), op);
    const double expect = 2.0 * rpm / 60.0;  // n = sqrt(80/20) = 2
    const double fa = AntiResonance(a, 0.8 * expect, 1.2 * expect);
    EXPECT_NEAR(fa / expect, 1.0, 0.005) << rpm;
    EXPECT_NEAR(fa / expect, 1.0, 1e-4) << rpm;  // measured: the light damping barely shifts it
  }
}

TEST(Cpa, AntiResonanceAtGivenOrder) {
  const Model model = LoadModelFromString(Rotor("order: 1.95"), "cpa.yaml");
  EXPECT_NEAR(dynamic_cast<const Cpa&>(*model.network->elements[2]).Arm(model.parameters.values().data()),
              0.08 / (1.95 * 1.95), 1e-15);
  OperatingPoint op;
  op.speed_rad_s = 1500 * kRpmToRadPerS;
  const Assembly a(*model.network, model.parameters.values(), op);
  const double expect = 1.95 * 1500 / 60.0;
  EXPECT_NEAR(AntiResonance(a, 0.8 * expect, 1.2 * expect) / expect, 1.0, 0.005);
}

TEST(Cpa, LinearisedMassStiffnessDampingMatchClosedForm) {
  const Model model = LoadModelFromString(Rotor("arm: 20 mm"), "cpa.yaml");
  OperatingPoint op;
  op.speed_rad_s = 1500 * kRpmToRadPerS;
  const Assembly a(*model.network, model.parameters.values(), op);
  ASSERT_EQ(a.nq(), 4);  // J_in, J_h, J_out, psi
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(a.nq());
  const auto t = a.ComputeTangent(0, a.q0().data(), zero.data(), a.z0().data(), true);
  const double m = 4 * 1.2, R = 0.08, r = 0.02, W = op.speed_rad_s;
  EXPECT_NEAR(t.M(1, 1), 0.04 + m * (R + r) * (R + r), 1e-14);
  EXPECT_NEAR(t.M(1, 3), m * (r * r + R * r), 1e-14);
  EXPECT_NEAR(t.M(3, 1), m * (r * r + R * r), 1e-14);
  EXPECT_NEAR(t.M(3, 3), m * r * r, 1e-14);
  EXPECT_NEAR(t.K(3, 3), m * R * r * W * W, 1e-9);
  EXPECT_NEAR(t.K(1, 3), 0.0, 1e-12);
  EXPECT_NEAR(t.C(3, 3), 0.0003, 1e-15);
  EXPECT_NEAR(t.C(1, 3), 0.0, 1e-12);
  EXPECT_NEAR(a.q0()[3], 0.0, 1e-15);
  // Pendulum natural frequency sqrt(K/M_pp) = n W.
  EXPECT_NEAR(std::sqrt(t.K(3, 3) / t.M(3, 3)) / W, 2.0, 1e-12);
}

TEST(Cpa, ExactTangentMatchesFiniteDifferenceAwayFromRest) {
  const Model model = LoadModelFromString(Rotor("arm: 20 mm", ", friction: 0.2 Nm, slip_speed: 0.05 rad/s"), "cpa.yaml");
  const auto& el = *model.network->elements[2];
  ElementState s;
  s.p = model.parameters.values().data();
  s.phi.resize(2);
  s.w.resize(2);
  s.mean_w.resize(2);
  s.phi << 0.1, 0.4;
  s.w << 160.0, 0.03;
  s.mean_w << 157.0, 0.0;
  ElementTangent exact, fd;
  el.ComputeTangent(s, exact);
  el.Element::ComputeTangent(s, fd);
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 2; ++j) {
      EXPECT_NEAR(exact.K(i, j), fd.K(i, j), 1e-6 * std::max(1.0, std::abs(exact.K(i, j)))) << i << j;
      EXPECT_NEAR(exact.C(i, j), fd.C(i, j), 1e-6 * std::max(1.0, std::abs(exact.C(i, j)))) << i << j;
    }
  // Forces against the point-mass equations.
  LocalVector f = LocalVector::Zero(2), z;
  el.AddForces(s, f, z);
  const double m = 4.8, R = 0.08, r = 0.02;
  EXPECT_NEAR(f[0], m * R * r * std::sin(0.4) * (2 * 160 * 0.03 + 0.03 * 0.03), 1e-12);
  EXPECT_NEAR(f[1], -m * R * r * 160 * 160 * std::sin(0.4) - 0.0003 * 0.03 - 0.2 * std::tanh(0.03 / 0.05), 1e-10);
  LocalMatrix M = LocalMatrix::Zero(2, 2);
  el.AddMass(s, M);
  EXPECT_NEAR(M(0, 0), m * (R * R + r * r + 2 * R * r * std::cos(0.4)), 1e-14);
  EXPECT_NEAR(M(0, 1), m * (r * r + R * r * std::cos(0.4)), 1e-14);
}

TEST(Cpa, PendulumFrictionUsesDescribingFunctionInTtfrf) {
  // With Coulomb friction on the pendulum the DF fixed point runs on psi' and converges; a
  // larger excitation slides the pendulum more freely, deepening the anti-resonance.
  const Model model = LoadModelFromString(Rotor("arm: 20 mm", ", friction: 0.05 Nm, slip_speed: 0.05 rad/s"), "cpa.yaml");
  const double f = 2.0 * 1500 / 60.0;
  double prev = 1e9;
  for (double T : {5.0, 50.0, 500.0}) {
    OperatingPoint op;
    op.speed_rad_s = 1500 * kRpmToRadPerS;
    op.amplitude_Nm = T;
    const Assembly a(*model.network, model.parameters.values(), op);
    const std::vector<double> fv = {f};
    const double mag = ComputeTtfrf(a, fv).magnitude[0];
    EXPECT_LT(mag, prev) << T;
    prev = mag;
  }
}

}  // namespace
}  // namespace ttfit::models
