// Simulator: linear steady state against the linear FRF, failure reports, exceptions thrown
// inside CVODE callbacks, signal names; the lash element's law and tangent.
#include "models/assembly.hpp"
#include "models/elements/lash.hpp"
#include "models/elements/linear_link.hpp"
#include "models/error.hpp"
#include "models/linear.hpp"
#include "models/model_loader.hpp"
#include "models/simulation/simulator.hpp"
#include "models/units.hpp"

#include <gtest/gtest.h>

#include <Eigen/Dense>

#include <cmath>
#include <complex>
#include <limits>
#include <string>
#include <vector>

namespace ttfit::models {
namespace {

std::string ConfigPath(const std::string& f) { return std::string(TTFIT_SOURCE_DIR) + "/configs/models/" + f; }

std::vector<double> Range(double t0, double t1, double dt) {
  std::vector<double> t;
  for (long k = 0; t0 + k * dt <= t1 + 1e-12; ++k) t.push_back(t0 + k * dt);
  return t;
}

// Least-squares fit y ~ a sin(wt) + b cos(wt) + c: returns a + j b scaled so that
// y = Im(X e^{jwt}) with X = a + j b ... i.e. the complex amplitude of the sin-referenced tone.
std::complex<double> FitTone(const std::vector<double>& t, const std::vector<double>& y, double w) {
  Eigen::MatrixXd A(static_cast<int>(t.size()), 3);
  Eigen::VectorXd b(static_cast<int>(t.size()));
  for (size_t i = 0; i < t.size(); ++i) {
    A(static_cast<int>(i), 0) = std::sin(w * t[i]);
    A(static_cast<int>(i), 1) = std::cos(w * t[i]);
    A(static_cast<int>(i), 2) = 1.0;
    b[static_cast<int>(i)] = y[i];
  }
  const Eigen::Vector3d x = A.colPivHouseholderQr().solve(b);
  // a sin + b cos = Im((a + j b) e^{jwt})
  return {x[0], x[1]};
}

// Linear 2-DOF dyno (Table 2.1) driven at J1 by a 15 Hz torque tone from rest: after the
// 22 Hz mode's transient has decayed (zeta ~ 0.01, sigma ~ 1.35 1/s: e^{-1.35*9} ~ 5e-6) the
// shaft torque's amplitude and phase equal the linear TTFRF's within 0.1 %.
TEST(Simulator, LinearSteadyStateMatchesFrf) {
  const Model m = LoadModel(ConfigPath("dyno_2dof.yaml"));
  const Assembly a(*m.network, m.parameters.values(), OperatingPoint{});
  const double f = 15.0, amp = 3.0, w = 2 * kPi * f;
  const std::vector<double> freq{f};
  const Ttfrf h = ComputeTtfrf(a, freq);
  SimulationOptions o;
  o.rtol = 1e-9;
  Simulator sim(a, o);
  const std::vector<double> warm{9.0};
  sim.Run(warm, {}, [&](double t) { return amp * std::sin(w * t); });
  EXPECT_DOUBLE_EQ(sim.time(), 9.0);
  const std::vector<double> t = Range(9.0, 10.0, 1.0 / 1500);
  const SimulationResult r = sim.Run(t, {"T_shaft"}, [&](double t) { return amp * std::sin(w * t); });
  const std::complex<double> X = FitTone(r.time_s, r.values[0], w) / amp;
  const double rel = std::abs(X - h.value[0]) / std::abs(h.value[0]);
  std::printf("2-DOF at %g Hz: |H| sim %.8g, linear %.8g, complex rel. error %.3g; steps %ld rhs %ld jac %ld\n", f,
              std::abs(X), h.magnitude[0], rel, r.steps, r.rhs_evaluations, r.jacobian_evaluations);
  EXPECT_LT(std::abs(std::abs(X) / h.magnitude[0] - 1.0), 1e-3);
  EXPECT_LT(rel, 1e-3);
  EXPECT_GT(r.rhs_evaluations, 0);
  EXPECT_GT(r.jacobian_evaluations, 0);
}

TEST(Simulator, OutputsAtExactTimesAndContinuesAcrossRuns) {
  const Model m = LoadModel(ConfigPath("msl_first.yaml"));
  const Assembly a(*m.network, m.parameters.values(), OperatingPoint{});
  Simulator once(a), split(a);
  once.ResetToInitialConditions();
  split.ResetToInitialConditions();
  const std::vector<double> all = Range(0.0, 0.5, 0.01);
  const std::vector<double> first(all.begin(), all.begin() + 26), second(all.begin() + 26, all.end());
  const auto r = once.Run(all, {"inertia3.phi", "inertia1.w", "damper.tau"}, nullptr);
  const auto r1 = split.Run(first, {"inertia3.phi"}, nullptr);
  const auto r2 = split.Run(second, {"inertia3.phi"}, nullptr);
  ASSERT_EQ(r.time_s.size(), all.size());
  for (size_t i = 0; i < all.size(); ++i) EXPECT_EQ(r.time_s[i], all[i]);
  EXPECT_EQ(r1.values[0][0], 0.0);  // t = 0 sampled without integrating
  // Restarting CVODE at 0.25 s changes the result only at the tolerance level.
  EXPECT_NEAR(r2.values[0].back(), r.values[0].back(), 1e-6);
  // Gear: inertia1 turns 10 times as fast as inertia2 (= -damper.w_rel).
  const auto g = once.Run(std::vector<double>{0.55}, {"inertia1.w", "damper.w_rel", "damper.tau"}, nullptr);
  EXPECT_NEAR(g.values[0][0], -10 * g.values[1][0], 1e-9 * std::abs(g.values[0][0]));
  EXPECT_NEAR(g.values[2][0], 10 * g.values[1][0], 1e-12);  // tau = d * w_rel
  // A gear is a constraint, not an element: unknown signal names are bad input naming the name.
  try {
    once.Run(std::vector<double>{0.6}, {"idealGear.tau"}, nullptr);
    FAIL() << "expected invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("'idealGear.tau'"), std::string::npos) << e.what();
  }
}

TEST(Simulator, TinyMaxStepsThrowsComputationErrorNamingTimeAndCoordinate) {
  const Model m = LoadModel(ConfigPath("msl_first.yaml"));
  const Assembly a(*m.network, m.parameters.values(), OperatingPoint{});
  SimulationOptions o;
  o.max_steps = 5;
  Simulator sim(a, o);
  sim.ResetToInitialConditions();
  try {
    sim.Run(std::vector<double>{1.0}, {"inertia3.phi"}, nullptr);
    FAIL() << "expected ComputationError";
  } catch (const ComputationError& e) {
    const std::string msg = e.what();
    std::printf("%s\n", msg.c_str());
    EXPECT_NE(msg.find("CV_TOO_MUCH_WORK"), std::string::npos) << msg;
    EXPECT_NE(msg.find("at t = "), std::string::npos) << msg;
    EXPECT_NE(msg.find("node '"), std::string::npos) << msg;
  }
}

TEST(Simulator, NonFiniteTorqueThrowsComputationErrorNamingTimeAndCoordinate) {
  // A torque that turns NaN at 0.5 s: the RHS stores a ComputationError (retrying smaller
  // steps cannot cure a NaN from a finite state) and Run rethrows it. (Absurd parameters such as a large negative damping do not make a BDF
  // method fail: its stability region covers most of the right half plane and it damps the
  // growth away, so a non-finite input is the reliable way to make a valid call fail.)
  const Model m = LoadModel(ConfigPath("dyno_2dof.yaml"));
  const Assembly a(*m.network, m.parameters.values(), OperatingPoint{});
  Simulator sim(a);
  try {
    sim.Run(std::vector<double>{0.25, 1.0}, {"T_shaft"},
            [](double t) { return t < 0.5 ? std::sin(100 * t) : std::numeric_limits<double>::quiet_NaN(); });
    FAIL() << "expected ComputationError";
  } catch (const ComputationError& e) {
    const std::string msg = e.what();
    std::printf("%s\n", msg.c_str());
    EXPECT_NE(msg.find("at t = 0.5"), std::string::npos) << msg;
    EXPECT_NE(msg.find("node 'J"), std::string::npos) << msg;
  }
  EXPECT_NEAR(sim.time(), 0.25, 1e-15);  // the last completed output
  // Tiny max_steps on a healthy run: CVODE's own failure, reported the same way.
  SimulationOptions o;
  o.max_steps = 5;
  Simulator limited(a, o);
  try {
    limited.Run(std::vector<double>{1.0}, {"T_shaft"}, [](double t) { return std::sin(100 * t); });
    FAIL() << "expected ComputationError";
  } catch (const ComputationError& e) {
    EXPECT_NE(std::string(e.what()).find("CV_TOO_MUCH_WORK"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("node 'J"), std::string::npos) << e.what();
  }
}

TEST(Simulator, ExceptionInCallbackDoesNotEscapeCvodeAndIsRethrown) {
  const Model m = LoadModel(ConfigPath("dyno_2dof.yaml"));
  const Assembly a(*m.network, m.parameters.values(), OperatingPoint{});
  Simulator sim(a);
  struct Boom : std::runtime_error {
    using std::runtime_error::runtime_error;
  };
  EXPECT_THROW(sim.Run(std::vector<double>{0.1, 0.2}, {"T_shaft"},
                       [](double t) -> double {
                         if (t > 0.05) throw Boom("boom in u(t)");
                         return 1.0;
                       }),
               Boom);
  // The simulator stays usable.
  sim.ResetToSteadyState();
  const auto r = sim.Run(std::vector<double>{0.1}, {"T_shaft", "J1.w", "shaft.w_rel"}, [](double) { return 0.0; });
  EXPECT_EQ(r.values[0][0], 0.0);
  EXPECT_EQ(r.values[1][0], 0.0);
}

TEST(Simulator, RejectsDecreasingOutputTimes) {
  const Model m = LoadModel(ConfigPath("dyno_2dof.yaml"));
  const Assembly a(*m.network, m.parameters.values(), OperatingPoint{});
  Simulator sim(a);
  EXPECT_THROW(sim.Run(std::vector<double>{0.2, 0.1}, {"T_shaft"}, nullptr), std::invalid_argument);
}

// --- lash -------------------------------------------------------------------------------

TEST(Lash, ElastoBacklashLawNeverPullsAndDampingNeverExceedsSpring) {
  const double k = 2e4, c = 50, b = kPi / 4;
  EXPECT_EQ(Lash::Evaluate(k, c, b, 0.3, 10).tau, 0.0);                             // inside the gap
  EXPECT_NEAR(Lash::Evaluate(k, c, b, b / 2 + 0.01, 1).tau, k * 0.01 + c * 1, 1e-9);  // spring + damper
  EXPECT_NEAR(Lash::Evaluate(k, c, b, b / 2 + 0.01, 10).tau, 2 * k * 0.01, 1e-9);     // damper capped at the spring
  EXPECT_EQ(Lash::Evaluate(k, c, b, b / 2 + 0.01, -10).tau, 0.0);                    // would pull: 0
  EXPECT_NEAR(Lash::Evaluate(k, c, b, -b / 2 - 0.01, -1).tau, -k * 0.01 - c, 1e-9);   // mirrored
  EXPECT_NEAR(Lash::Evaluate(k, c, b, -b / 2 - 0.01, -10).tau, -2 * k * 0.01, 1e-9);
  EXPECT_EQ(Lash::Evaluate(k, c, b, -b / 2 - 0.01, 10).tau, 0.0);
  // Tangent against central differences away from the switching surfaces.
  for (double phi : {-1.0, -0.5, 0.1, 0.5, 1.0}) {
    for (double w : {-30.0, -3.0, 0.5, 3.0, 30.0}) {
      const auto law = Lash::Evaluate(k, c, b, phi, w);
      const double h = 1e-7;
      const double dphi = (Lash::Evaluate(k, c, b, phi + h, w).tau - Lash::Evaluate(k, c, b, phi - h, w).tau) / (2 * h);
      const double dw = (Lash::Evaluate(k, c, b, phi, w + h).tau - Lash::Evaluate(k, c, b, phi, w - h).tau) / (2 * h);
      EXPECT_NEAR(law.dtau_dphi, dphi, 1e-4 * k) << phi << " " << w;
      EXPECT_NEAR(law.dtau_dw, dw, 1e-4 * c) << phi << " " << w;
      EXPECT_GE(law.tau * phi, 0.0);  // never pulls
    }
  }
}

TEST(Lash, LinearisedEngagedOutsideTheGapOpenInside) {
  const std::vector<double> p{100.0, 2.0, 0.2};  // k, c, b
  const Lash lash("l", {0, kGround}, 0, 1, 2);
  EXPECT_TRUE(lash.IsCompliant());
  ElementState s;
  s.p = p.data();
  s.phi.setZero(2);
  s.w.setZero(2);
  s.mean_w.setZero(2);
  ElementTangent t;
  for (double phi0 : {0.15, -0.15}) {
    s.phi[0] = phi0;
    lash.Linearize(s, LinearizationContext{}, t);
    EXPECT_EQ(t.K(0, 0), 100.0);
    EXPECT_EQ(t.C(0, 0), 2.0);
    EXPECT_EQ(t.K(0, 1), -100.0);
  }
  for (double phi0 : {0.0, 0.05, 0.1, -0.1}) {  // inside the gap, and exactly at its edge: open
    s.phi[0] = phi0;
    lash.Linearize(s, LinearizationContext{}, t);
    EXPECT_EQ(t.K.cwiseAbs().maxCoeff(), 0.0) << phi0;
    EXPECT_EQ(t.C.cwiseAbs().maxCoeff(), 0.0) << phi0;
  }
  // The exact tangent used by the simulator's Jacobian: damper capped at high closing speed.
  s.phi[0] = 0.15;
  s.w[0] = 100.0;  // tau_d = 200 > tau_c = 5
  lash.ComputeTangent(s, t);
  EXPECT_EQ(t.K(0, 0), 200.0);
  EXPECT_EQ(t.C(0, 0), 0.0);
}

// The tolerance rule (simulator.hpp, "Tolerances"): every absolute tolerance is rtol times its
// state's scale, element states by the element's own (open_tc_a's rig: the converter's two lag
// torques, 1 N m, and the dyno controller's integral, 1e-2 rad); atol_* > 0 overrides a class.
TEST(Simulator, AbsoluteTolerancesAreRtolTimesEachStatesScale) {
  const Model m = LoadModel(std::string(TTFIT_SOURCE_DIR) + "/configs/campaigns/open_tc_a/truth.yaml");
  const Assembly a(*m.network, m.parameters.values(), OperatingPoint{kRpmToRadPerS * 1500, 75, 20, true});
  const int n = a.nq();
  ASSERT_EQ(a.nz(), 3);
  SimulationOptions o;
  o.rtol = 1e-8;
  std::vector<double> t = StateTolerances(a, o);
  ASSERT_EQ(t.size(), static_cast<size_t>(2 * n + 3));
  for (int i = 0; i < n; ++i) EXPECT_DOUBLE_EQ(t[i], 1e-10) << "angle " << i;
  for (int i = n; i < 2 * n; ++i) EXPECT_DOUBLE_EQ(t[i], 1e-8) << "speed " << i;
  std::vector<double> z(t.begin() + 2 * n, t.end());
  std::vector<double> want;
  for (const auto& e : m.network->elements) {
    if (e->type() == "torque_converter") want.insert(want.end(), {1e-8, 1e-8});
    if (e->type() == "pi_speed_controller") want.push_back(1e-10);
  }
  ASSERT_EQ(want.size(), 3u);
  for (size_t k = 0; k < 3; ++k) EXPECT_DOUBLE_EQ(z[k], want[k]) << "state " << k;
  EXPECT_DOUBLE_EQ(SpeedTolerance(o), 1e-8);
  o.atol_angle = 1e-12, o.atol_speed = 1e-11, o.atol_state = 1e-13;
  t = StateTolerances(a, o);
  for (int i = 0; i < 2 * n + 3; ++i) EXPECT_DOUBLE_EQ(t[i], i < n ? 1e-12 : i < 2 * n ? 1e-11 : 1e-13) << i;
  EXPECT_DOUBLE_EQ(SpeedTolerance(o), 1e-11);
}

}  // namespace
}  // namespace ttfit::models
