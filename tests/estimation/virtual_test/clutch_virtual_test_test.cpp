// The virtual test of a rig with an engaged lock-up clutch (models/elements/clutch.hpp): the
// records integrate its exact stick-slip, the periodic search runs in the simulator's
// coordinates (the clutch free to slip, its slip angle a neutral direction). A clutch that
// holds at every tone gives the linear TTFRF of the rigidly joined network; one that slips at the
// damper resonance passes less torque there and the same TTFRF where it holds; one that cannot
// hold the mean torque has no steady state (models::Assembly), in one line.
#include "estimation/signal/test_plan.hpp"
#include "estimation/virtual_test/virtual_test.hpp"
#include "models/assembly.hpp"
#include "models/error.hpp"
#include "models/linear.hpp"
#include "models/model_loader.hpp"
#include "models/units.hpp"

#include <fmt/core.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <string>
#include <vector>

namespace ttfit::estimation {
namespace {

constexpr double kJturbine = 0.06;  // kg m^2
constexpr double kMean = 150, kAmplitude = 10;  // N m

// A locked converter on a rig: actuator -> input shaft -> cover -| lock-up clutch |- turbine ->
// damper -> hub -> output shaft -> dyno (speed controlled). The clutch holds peak cgeo mu fn =
// 0.1 m * 0.1 * fn_max. The TTFRF is T_out over the excitation torque (no T_in sensor), so that
// what the clutch passes reaches T_out through the linear network downstream of it.
models::Model LockupRig(double fn_max_kN) {
  return models::LoadModelFromString(fmt::format(R"(model: lockup_rig
nodes:
  actuator: {{inertia: 0.05 kg m^2}}
  cover:    {{inertia: 0.2 kg m^2}}
  turbine:  {{inertia: {} kg m^2}}
  hub:      {{inertia: 0.012 kg m^2}}
  dyno:     {{inertia: 1.5 kg m^2}}
elements:
  in_shaft:     {{type: spring, between: [actuator, cover], stiffness: 12000 Nm/rad}}
  lockup:       {{type: clutch, between: [cover, turbine], mu: 0.1, cgeo: 0.1, fn_max: {} kN}}
  damper:       {{type: spring, between: [turbine, hub], stiffness: 17 Nm/deg}}
  damper_loss:  {{type: damper, between: [turbine, hub], damping: 0.05 Nm/rpm}}
  out_shaft:    {{type: spring, between: [hub, dyno], stiffness: 9500 Nm/rad}}
  dyno_control: {{type: pi_speed_controller, node: dyno, kp: 8 Nm s/rad, ki: 80 Nm/rad}}
excitation: {{node: actuator}}
sensors:
  T_out:    {{torque_of: out_shaft}}
  T_damper: {{torque_of: [damper, damper_loss]}}
  S_turb:   {{speed_of: turbine}}
ttfrf: {{output: T_out}}
)",
                                                 kJturbine, fn_max_kN),
                                     "lockup_rig.yaml");
}

signal::TestPlan Plan() {
  return signal::ParseTestPlan(fmt::format("name: lockup\nsampling: {{fs: 1024 Hz, settle: 1 s, record: 2 s}}\n"
                                           "spectral: {{df: 1 Hz, overlap: 0.5, window: hann}}\n"
                                           "frequencies: {{start: 4 Hz, stop: 40 Hz, step: 3 Hz}}\n"
                                           "excitation: {{tones_per_record: 1, phases: zero}}\n"
                                           "points:\n  - {{speed: 1500 rpm, mean_torque: {} Nm, amplitude: {} Nm, label: p}}\n",
                                           kMean, kAmplitude),
                               "lockup_plan.yaml");
}

models::OperatingPoint Op() { return {1500 * models::kRpmToRadPerS, kMean, kAmplitude, false}; }

// The stuck network's linear response (the clutch held rigid): the TTFRF, and the dynamic torque
// the clutch carries per N m of excitation, T_damper + J_turbine dw_turbine/dt (the turbine's
// balance).
struct Stuck {
  models::Ttfrf ttfrf;
  std::vector<double> clutch_per_Nm;
};

Stuck StuckResponse(const models::Model& m, const std::vector<double>& f) {
  const models::Assembly a(*m.network, m.parameters.values(), Op());
  EXPECT_TRUE(a.holds_clutches());
  Stuck s{models::ComputeTtfrf(a, f), {}};
  const models::StateSpace ss = models::ComputeStateSpace(a);
  const Eigen::MatrixXcd H = models::ComputeFrequencyResponse(ss, f);
  const auto col = [&](const char* n) {
    return static_cast<Eigen::Index>(std::find(ss.output_names.begin(), ss.output_names.end(), n) - ss.output_names.begin());
  };
  for (size_t i = 0; i < f.size(); ++i) {
    const std::complex<double> jw(0, 2 * M_PI * f[i]);
    const auto k = static_cast<Eigen::Index>(i);
    s.clutch_per_Nm.push_back(std::abs(H(k, col("T_damper")) + kJturbine * jw * H(k, col("S_turb"))));
  }
  return s;
}

TEST(ClutchVirtualTest, AClutchThatHoldsGivesTheRigidlyJoinedNetworksTtfrf) {
  const models::Model m = LockupRig(100);  // holds 1000 N m: stuck at every tone
  const signal::TestPlan plan = Plan();
  const VirtualTestResult r = RunVirtualTest(m, plan);
  const data::MeasuredPoint& p = r.dataset.points.at(0);
  const Stuck stuck = StuckResponse(m, p.frequency_Hz);
  EXPECT_GT(r.points[0].periodic_records, 0) << "the periodic search runs in the simulator's coordinates";
  double worst = 0;
  for (size_t i = 0; i < p.frequency_Hz.size(); ++i) worst = std::max(worst, std::abs(p.ttfrf[i] / stuck.ttfrf.magnitude[i] - 1));
  std::printf("held: %d records periodic, %d settled; worst |H| against the stuck network's %.2e\n", r.points[0].periodic_records,
              r.points[0].settled_records, worst);
  for (size_t i = 0; i < p.frequency_Hz.size(); ++i) {
    ASSERT_LT(kMean + kAmplitude * stuck.clutch_per_Nm[i], 1000);
    // 1e-3: ten times what the periodic orbit and Hann processing leave here (1.0e-4)
    EXPECT_NEAR(p.ttfrf[i] / stuck.ttfrf.magnitude[i], 1, 1e-3) << p.frequency_Hz[i] << " Hz";
    EXPECT_NEAR(std::remainder(p.phase_deg[i] - stuck.ttfrf.phase_deg[i], 360), 0, 0.06) << p.frequency_Hz[i] << " Hz";
  }
}

TEST(ClutchVirtualTest, AClutchThatSlipsAtTheResonancePassesLessTorqueThereOnly) {
  const signal::TestPlan plan = Plan();
  const Stuck stuck = StuckResponse(LockupRig(100), plan.frequencies_Hz);
  const auto peak = std::max_element(stuck.clutch_per_Nm.begin(), stuck.clutch_per_Nm.end());
  const double dyn_max = kAmplitude * *peak;
  // The clutch holds the mean torque and 60 % of the largest dynamic torque the stuck clutch
  // would carry: it slips in the records of the tones that ask more, and only there.
  const double capacity = kMean + 0.6 * dyn_max;
  const models::Model m = LockupRig(capacity / (0.1 * 0.1) / 1000);
  const VirtualTestResult res = RunVirtualTest(m, plan);
  const data::MeasuredPoint& p = res.dataset.points.at(0);
  ASSERT_EQ(p.frequency_Hz.size(), plan.frequencies_Hz.size());
  // The records where it holds start at their periodic state; where it slips each cycle the
  // periodic search may stall (here the 10 Hz record's does) and that record settles from the
  // steady state, as the rig does.
  std::printf("slipping: %d records periodic, %d settled (%s)\n", res.points[0].periodic_records, res.points[0].settled_records,
              res.points[0].settle_reason.c_str());
  int held = 0;
  for (size_t i = 0; i < p.frequency_Hz.size(); ++i) {
    const double dyn = kAmplitude * stuck.clutch_per_Nm[i];
    const double ratio = p.ttfrf[i] / stuck.ttfrf.magnitude[i];
    if (kMean + dyn < capacity - 0.2 * dyn_max) {  // held all along, with a margin for the start-up
      ++held;
      EXPECT_NEAR(ratio, 1, 1e-3) << p.frequency_Hz[i] << " Hz: held, the stuck network's TTFRF";
    }
  }
  std::printf("slipping: %d of %zu tones held\n", held, p.frequency_Hz.size());
  EXPECT_GE(held, 5);
  EXPECT_GE(res.points[0].periodic_records, held);
  // Where the stuck clutch would carry the most, it slides for part of each cycle at its
  // friction torque: the dynamic torque it passes to the linear network downstream, and so T_out,
  // falls below the stuck network's.
  const size_t k = static_cast<size_t>(peak - stuck.clutch_per_Nm.begin());
  const double ratio = p.ttfrf[k] / stuck.ttfrf.magnitude[k];
  std::printf("at %.0f Hz the slipping clutch passes %.3f of the stuck TTFRF\n", p.frequency_Hz[k], ratio);
  EXPECT_LT(ratio, 0.9) << p.frequency_Hz[k] << " Hz";
}

TEST(ClutchVirtualTest, AClutchThatCannotHoldTheMeanTorqueIsRefused) {
  const models::Model m = LockupRig(10);  // holds 100 N m < 150 N m
  try {
    RunVirtualTest(m, Plan());
    ADD_FAILURE() << "a point whose clutch slips at the steady state ran";
  } catch (const models::ComputationError& e) {
    EXPECT_EQ(std::string(e.what()),
              "lockup_rig.yaml: no steady state at 1500 rpm with 150 Nm mean torque: clutch 'lockup' would carry 150 Nm and "
              "holds 100 Nm (peak cgeo mu fn): it slips, and its two sides would not turn at one speed; raise its normal "
              "force or lower the torque it carries");
  }
}

}  // namespace
}  // namespace ttfit::estimation
