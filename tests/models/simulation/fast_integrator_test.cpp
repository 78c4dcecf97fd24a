// The virtual test's fast settings (Integrator::Auto -> fixed-step RK4 at h = min(1/fs,
// 1.5/rho, 0.2/omega)) against a tight CVODE BDF run (rtol 1e-10, absolute tolerances scaled
// to the perturbation coordinates) on a friction rig record: the locked one-stage damper truth
// (tanh friction 4 Nm at 2000 rpm, slip speed 0.3 rad/s, PI dyno controller) driven at its
// damper resonance, where the friction slips and sticks every cycle. The TTFRF T_out/T_in at
// the tone (DFT over whole periods) must agree within 0.1 % (the accuracy budget);
// measured ~1e-6.
#include "models/assembly.hpp"
#include "models/model_loader.hpp"
#include "models/simulation/simulator.hpp"
#include "models/units.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <string>
#include <vector>

namespace ttfit::models {
namespace {

std::complex<double> Tone(const std::vector<double>& y, double f, double fs) {
  std::complex<double> acc = 0;
  for (size_t i = 0; i < y.size(); ++i) acc += y[i] * std::polar(1.0, -2 * kPi * f * static_cast<double>(i) / fs);
  return acc;
}

struct Out {
  std::complex<double> h;
  SimulationResult r;
};

Out RunRecord(const Assembly& a, const SimulationOptions& o, double f) {
  const double fs = 2048, settle = 2.0, record = 2.5;  // 26 periods of 10.4 Hz
  std::vector<double> t;
  for (long k = 0; k < static_cast<long>(record * fs); ++k) t.push_back(settle + static_cast<double>(k) / fs);
  Simulator sim(a, o);
  const double mean = a.operating_point().mean_torque_Nm;
  Out out;
  out.r = sim.Run(t, {"T_in", "T_out"}, [&](double tt) { return mean + 10.0 * std::sin(2 * kPi * f * tt + 0.7); });
  out.h = Tone(out.r.values[1], f, fs) / Tone(out.r.values[0], f, fs);
  return out;
}

TEST(FastIntegrator, FrictionRigRecordWithinBudgetOfTightBdf) {
  const Model m = LoadModel(std::string(TTFIT_SOURCE_DIR) + "/configs/campaigns/one_stage_td_locked/truth.yaml");
  const Assembly a(*m.network, m.parameters.values(), OperatingPoint{2000 * kRpmToRadPerS, 150.0, 10.0});
  const double f = 10.4;
  SimulationOptions ref;
  ref.integrator = Integrator::Bdf;
  ref.rtol = 1e-10;
  ref.atol_angle = ref.atol_state = 1e-14;
  ref.atol_speed = 1e-12;
  SimulationOptions fast;  // what the virtual test's record back end uses
  fast.integrator = Integrator::Auto;
  fast.rtol = kRecordRtol;
  fast.fixed_step_max_s = 0.2 / (2 * kPi * f);
  const Out r = RunRecord(a, ref, f);
  const Out x = RunRecord(a, fast, f);
  // The fast path really is the fixed step (no Jacobians, 4 RHS per step, one step per sample).
  EXPECT_EQ(x.r.jacobian_evaluations, 0);
  EXPECT_EQ(x.r.rhs_evaluations, 4 * x.r.steps);
  EXPECT_LT(x.r.steps, 2 * static_cast<long>(4.5 * 2048));
  // The friction is active: the response is far from the stuck (friction-locked) rig.
  EXPECT_GT(std::abs(r.h), 1.0);
  EXPECT_LT(std::abs(x.h / r.h - 1.0), 1e-3) << "fast " << std::abs(x.h) << " ref " << std::abs(r.h);
  EXPECT_LT(std::abs(std::arg(x.h / r.h)), 1e-3);
}

// The forced fixed step on the linear 2-DOF dyno (free rigid mode, lightly damped 22 Hz shaft
// mode) from rest, 15 Hz tone, step bound 0.2/omega: the shaft torque follows a tight BDF run
// sample by sample within 0.1 % of the excitation amplitude.
TEST(FastIntegrator, FixedStepOnDynoMatchesTightBdf) {
  const Model m = LoadModel(std::string(TTFIT_SOURCE_DIR) + "/configs/models/dyno_2dof.yaml");
  const Assembly a(*m.network, m.parameters.values(), OperatingPoint{});
  std::vector<double> t;
  for (int k = 0; k <= 2000; ++k) t.push_back(1e-3 * k);
  const double f = 15.0;
  auto u = [f](double tt) { return 3.0 * std::sin(2 * kPi * f * tt); };
  SimulationOptions o;
  o.integrator = Integrator::FixedRk4;
  o.fixed_step_max_s = 0.2 / (2 * kPi * f);
  Simulator sim(a, o);
  const auto r = sim.Run(t, {"T_shaft"}, u);
  EXPECT_EQ(r.jacobian_evaluations, 0);
  SimulationOptions b;
  b.rtol = 1e-10;
  b.atol_angle = b.atol_state = 1e-13;
  b.atol_speed = 1e-11;
  Simulator ref(a, b);
  const auto rr = ref.Run(t, {"T_shaft"}, u);
  double worst = 0;
  for (size_t i = 0; i < t.size(); ++i) worst = std::max(worst, std::abs(r.values[0][i] - rr.values[0][i]));
  EXPECT_LT(worst, 1e-3 * 3.0);
}

}  // namespace
}  // namespace ttfit::models
