// Exact stick-slip clutches (models/elements/clutch.hpp) in the time simulation, against closed
// forms: a flywheel braked by a clutch to ground stops at J w0 / T and then stays stuck (no
// chattering, no creep); with mu rising in the slip speed it decays exponentially to its stop;
// a torque ramp breaks a stuck clutch away at peak T0 and the slide follows J w' = tau - T0; two
// inertias clamped together move as the pinned network does, the clutch carrying the torque
// the rigid joint needs; a one-way clutch holds against reverse torque and lets go forward.
// Bad setups (peak below 1, a torque sensor on a clutch, fixed-step RK4, the linear FRF) get
// one-line errors. The Modelica examples OneWayClutch and CoupledClutches are in
// tests/models/simulation/msl_reference_test.cpp.
#include "models/assembly.hpp"
#include "models/error.hpp"
#include "models/linear.hpp"
#include "models/model_loader.hpp"
#include "models/simulation/simulator.hpp"
#include "models/units.hpp"

#include <fmt/core.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace ttfit::models {
namespace {

std::vector<double> Times(double end, int n) {
  std::vector<double> t;
  for (int i = 0; i <= n; ++i) t.push_back(end * i / n);
  return t;
}

SimulationOptions Tight() {
  SimulationOptions o;
  o.rtol = 1e-10;
  o.atol_angle = 1e-12;
  o.atol_speed = 1e-10;
  return o;
}

// The model's free simulation from its initial conditions at tight tolerances.
SimulationResult FreeRun(const std::string& yaml, const std::string& file, const std::vector<double>& t,
                         const std::vector<std::string>& signals) {
  const Model m = LoadModelFromString(yaml, file);
  const Assembly a(*m.network, m.parameters.values(), {});
  Simulator sim(a, Tight());
  sim.ResetToInitialConditions();
  return sim.Run(t, signals, nullptr);
}

// Flywheel J = 0.5 kg m^2 at 100 rad/s on a clutch to ground, sliding torque
// T = cgeo mu fn = 0.1 m * 0.4 * 250 N = 10 N m: w = w0 - T t / J until t* = J w0 / T = 5 s,
// angle w0 t - T t^2 / (2 J); stuck from there on (peak 1.2: no torque acts on it).
TEST(Clutch, BrakedFlywheelStopsAtTheClosedFormTimeAndStaysStuck) {
  const std::vector<double> t = Times(8.0, 800);
  const auto r = FreeRun(
      "model: brake\n"
      "nodes:\n  fly: {inertia: 0.5 kg m^2, speed: 100 rad/s}\n"
      "elements:\n"
      "  brake: {type: clutch, between: [fly, ground], mu: 0.4, peak: 1.2, cgeo: 100 mm, fn_max: 250 N}\n",
      "brake.yaml", t, {"fly.w", "fly.phi", "brake.tau", "brake.mode"});
  const double J = 0.5, w0 = 100, T = 10, ts = J * w0 / T;
  for (size_t i = 0; i < t.size(); ++i) {
    const double x = std::min(t[i], ts);
    const double w = t[i] < ts ? w0 - T * t[i] / J : 0.0;
    const double phi = w0 * x - T * x * x / (2 * J);
    EXPECT_NEAR(r.values[0][i], w, 1e-7) << "w at " << t[i] << " s";
    EXPECT_NEAR(r.values[1][i], phi, 1e-7) << "angle at " << t[i] << " s";
    if (t[i] < ts - 1e-6) {
      EXPECT_EQ(r.values[3][i], 1.0) << "sliding forward at " << t[i];
      EXPECT_NEAR(r.values[2][i], T, 1e-12);  // carried torque: the friction on the ground side
    } else if (t[i] > ts + 1e-6) {
      EXPECT_EQ(r.values[3][i], 0.0) << "stuck at " << t[i];
      EXPECT_EQ(r.values[0][i], 0.0) << "no creep after the stop";
      EXPECT_NEAR(r.values[2][i], 0.0, 1e-12);
    }
  }
  EXPECT_EQ(r.events, 1) << "one switch (slide -> stuck), no chattering";
}

// mu(slip) = 0.2 + 0.002 s/rad * slip (a table, linear in the slip speed): with a = cgeo fn k / J
// and b = mu0 / k, J w' = -cgeo fn (mu0 + k w) gives w = (w0 + b) e^(-a t) - b until
// t* = ln((w0 + b) / b) / a.
TEST(Clutch, SlipDependentMuGivesTheExponentialStop) {
  const std::vector<double> t = Times(3.0, 300);
  const auto r = FreeRun(
      "model: brake_mu\n"
      "nodes:\n  fly: {inertia: 0.5 kg m^2, speed: 100 rad/s}\n"
      "elements:\n"
      "  brake:\n"
      "    type: clutch\n"
      "    between: [fly, ground]\n"
      "    mu: {table: {slip_speed: {values: [0, 200], unit: rad/s}, mu: [0.2, 0.6]}}\n"
      "    cgeo: 1 m\n"
      "    fn_max: 100 N\n",
      "brake_mu.yaml", t, {"fly.w"});
  const double J = 0.5, w0 = 100, mu0 = 0.2, k = 0.002, fn = 100;
  const double aa = fn * k / J, b = mu0 / k, ts = std::log((w0 + b) / b) / aa;
  ASSERT_LT(ts, 3.0);
  for (size_t i = 0; i < t.size(); ++i) {
    const double w = t[i] < ts ? (w0 + b) * std::exp(-aa * t[i]) - b : 0.0;
    EXPECT_NEAR(r.values[0][i], w, 1e-6 * w0) << "w at " << t[i] << " s";
  }
}

// A clutch holds an inertia (J = 2) to ground; a torque ramp r t (r = 4 N m/s) acts on it.
// Static limit peak mu cgeo fn = 1.5 * 0.5 * 1 m * 8 N = 6 N m: stuck until t_b = 1.5 s (the
// clutch carries the ramp), then it slides against T0 = 4 N m:
//   J w = r (t^2 - t_b^2) / 2 - T0 (t - t_b).
TEST(Clutch, TorqueRampBreaksItAwayAtThePeakTorque) {
  const std::vector<double> t = Times(3.0, 300);
  const auto r = FreeRun(
      "model: breakaway\n"
      "nodes:\n  m: {inertia: 2 kg m^2}\n"
      "elements:\n"
      "  drive: {type: torque_source, node: m, waveforms: [{type: ramp, height: 40 Nm, duration: 10 s}]}\n"
      "  hold: {type: clutch, between: [m, ground], mu: 0.5, peak: 1.5, cgeo: 1 m, fn_max: 8 N}\n",
      "breakaway.yaml", t, {"m.w", "hold.tau", "hold.mode"});
  const double J = 2, rr = 4, T0 = 4, tb = 1.5;
  for (size_t i = 0; i < t.size(); ++i) {
    const double x = t[i];
    const double w = x > tb ? (rr * (x * x - tb * tb) / 2 - T0 * (x - tb)) / J : 0.0;
    EXPECT_NEAR(r.values[0][i], w, 1e-7) << "w at " << x << " s";
    if (x < tb - 1e-6) {
      EXPECT_EQ(r.values[2][i], 0.0);
      EXPECT_NEAR(r.values[1][i], rr * x, 1e-9) << "the clutch carries the ramp (to ground) at " << x;
    } else if (x > tb + 1e-6) {
      EXPECT_EQ(r.values[2][i], 1.0);
      EXPECT_NEAR(r.values[1][i], T0, 1e-12);
    }
  }
}

// J1 = 1 and J2 = 3 clamped by a clutch far above what a 20 N m, 7 Hz torque on J1 needs: they
// turn as one (w_rel = 0 exactly), as the network with the two nodes pinned does, and the clutch
// carries J2's share of the torque, J2 / (J1 + J2) tau(t).
TEST(Clutch, ClampedInertiasMoveAsThePinnedNetwork) {
  const std::string nodes = "nodes:\n  j1: {inertia: 1 kg m^2, speed: 5 rad/s}\n  j2: {inertia: 3 kg m^2, speed: 5 rad/s}\n";
  const std::string drive = "  drive: {type: torque_source, node: j1, tones: [{frequency: 7 Hz, amplitude: 20 Nm}]}\n";
  const Model clutched = LoadModelFromString("model: c\n" + nodes + "elements:\n" + drive +
                                                 "  lock: {type: clutch, between: [j1, j2], mu: 0.3, peak: 1.1, cgeo: 1 m, fn_max: 1000 N}\n",
                                             "c.yaml");
  const Model pinned = LoadModelFromString("model: p\n" + nodes + "elements:\n" + drive + "  lock: {type: pinned, nodes: [j1, j2]}\n",
                                           "p.yaml");
  const Assembly ac(*clutched.network, clutched.parameters.values(), {});
  const Assembly ap(*pinned.network, pinned.parameters.values(), {});
  Simulator sc(ac, Tight()), sp(ap, Tight());
  sc.ResetToInitialConditions();
  sp.ResetToInitialConditions();
  const std::vector<double> t = Times(1.0, 500);
  const auto rc = sc.Run(t, {"j1.phi", "j2.w", "lock.w_rel", "lock.tau", "lock.mode"}, nullptr);
  const auto rp = sp.Run(t, {"j1.phi", "j2.w"}, nullptr);
  for (size_t i = 0; i < t.size(); ++i) {
    EXPECT_NEAR(rc.values[0][i], rp.values[0][i], 1e-9) << t[i];
    EXPECT_NEAR(rc.values[1][i], rp.values[1][i], 1e-9) << t[i];
    EXPECT_NEAR(rc.values[2][i], 0.0, 1e-12) << t[i];  // held: round-off of the joint speeds only
    EXPECT_EQ(rc.values[4][i], 0.0) << t[i];
    // The force on port 1 (j2) is what accelerates j2: tau = J2 w2'. With w2 = 5 + (20 / 4) (1 -
    // cos(2 pi 7 t)) / (2 pi 7), J2 w2' = 3 * 5 sin(2 pi 7 t).
    EXPECT_NEAR(rc.values[3][i], 15.0 * std::sin(2 * M_PI * 7 * t[i]), 1e-7) << t[i];
  }
  EXPECT_EQ(rc.events, 0);
}

// A one-way clutch [m, ground] with no normal force: the freewheel lets m turn forward freely
// and holds it against backward torque. Torque on m: a ramp to -5 N m over 0.1 s, +10 N m more
// from 1 s. m stays at rest (the freewheel carries the reverse torque) until 1 s, then
// accelerates at 5 / J.
TEST(OneWayClutch, FreewheelHoldsReverseTorqueAndReleasesForward) {
  const std::vector<double> t = Times(2.0, 200);
  const auto r = FreeRun(
      "model: freewheel\n"
      "nodes:\n  m: {inertia: 0.5 kg m^2}\n"
      "elements:\n"
      "  drive:\n"
      "    type: torque_source\n"
      "    node: m\n"
      "    waveforms: [{type: ramp, height: -5 Nm, duration: 0.1 s}, {type: step, height: 10 Nm, start: 1 s}]\n"
      "  fw: {type: one_way_clutch, between: [m, ground], mu: 0.1, cgeo: 1 m, fn_max: 1 N, engagement: 0}\n",
      "freewheel.yaml", t, {"m.w", "fw.tau", "fw.mode"});
  for (size_t i = 0; i < t.size(); ++i) {
    if (t[i] < 1 - 1e-9) {
      EXPECT_EQ(r.values[0][i], 0.0) << t[i];
      EXPECT_NEAR(r.values[1][i], -5.0 * std::min(1.0, t[i] / 0.1), 1e-9) << "the freewheel carries the reverse torque at " << t[i];
      EXPECT_EQ(r.values[2][i], 0.0);
    } else if (t[i] > 1 + 1e-9) {
      EXPECT_NEAR(r.values[0][i], 10.0 * (t[i] - 1), 1e-8) << t[i];
      EXPECT_EQ(r.values[2][i], 1.0);
    }
  }
  // Started turning backwards, it is refused.
  const Model back = LoadModelFromString(
      "model: back\nnodes:\n  m: {inertia: 0.5 kg m^2, speed: -1 rad/s}\n"
      "elements:\n  fw: {type: one_way_clutch, between: [m, ground], mu: 0.1, fn_max: 1 N}\n",
      "back.yaml");
  const Assembly ab(*back.network, back.parameters.values(), {});
  Simulator sb(ab, Tight());
  sb.ResetToInitialConditions();
  try {
    sb.Run(Times(0.1, 2), {"m.w"}, nullptr);
    FAIL() << "a freewheel turning backwards was accepted";
  } catch (const ComputationError& e) {
    EXPECT_NE(std::string(e.what()).find("one_way_clutch 'fw' has w_rel = -1"), std::string::npos) << e.what();
  }
}

// A rig with an engaged clutch between hub and turbine: act (excitation) - spring - hub -
// clutch - turbine - spring - dyno (PI speed controller) at 1500 rpm. With a tone amplitude,
// a torque source on act drives it (150 Nm mean plus a 31 Hz tone: free simulations); without,
// the operating point's mean torque does (the linear analysis).
std::string ClutchRig(const std::string& joint, const std::string& amplitude = "") {
  return "model: clutch_rig\n"
         "nodes:\n"
         "  act: {inertia: 0.05 kg m^2}\n  hub: {inertia: 0.2 kg m^2}\n  turbine: {inertia: 0.1 kg m^2}\n"
         "  out: {inertia: 0.02 kg m^2}\n  dyno: {inertia: 1.5 kg m^2}\n"
         "elements:\n"
         "  in_shaft: {type: spring_damper, between: [act, hub], stiffness: 12000 Nm/rad, damping: 0.5 Nm s/rad}\n" +
         joint +
         "  damper: {type: spring_damper, between: [turbine, out], stiffness: 20 Nm/deg, damping: 0.2 Nm s/rad}\n"
         "  out_shaft: {type: spring, between: [out, dyno], stiffness: 9500 Nm/rad}\n"
         "  control: {type: pi_speed_controller, node: dyno, kp: 8 Nm s/rad, ki: 80 Nm/rad}\n" +
         (amplitude.empty() ? std::string()
                             : "  drive: {type: torque_source, node: act, mean: 150 Nm, tones: [{frequency: 31 Hz, amplitude: " + amplitude +
                                   "}]}\n") +
         "excitation: {node: act}\n"
         "sensors:\n  T_in: {torque_of: in_shaft}\n  T_out: {torque_of: out_shaft}\n"
         "ttfrf: {input: T_in, output: T_out}\n";
}
const std::string kHeld = "  lock: {type: clutch, between: [hub, turbine], mu: 0.12, peak: 1.2, cgeo: 0.1 m, fn_max: 15 kN}\n";
const std::string kPinned = "  lock: {type: pinned, nodes: [hub, turbine]}\n";

// Engaged, the clutch is stuck in the linear analysis: the TTFRF equals the pinned network's.
TEST(Clutch, EngagedClutchLinearFrfEqualsThePinnedNetwork) {
  const Model held = LoadModelFromString(ClutchRig(kHeld), "held.yaml");
  const Model pinned = LoadModelFromString(ClutchRig(kPinned), "pinned.yaml");
  const OperatingPoint op{1500 * kRpmToRadPerS, 150, 2};
  const Assembly ah(*held.network, held.parameters.values(), op), ap(*pinned.network, pinned.parameters.values(), op);
  EXPECT_TRUE(ah.holds_clutches());
  std::vector<double> f;
  for (int i = 1; i <= 200; ++i) f.push_back(0.5 * i);
  const Ttfrf th = ComputeTtfrf(ah, f), tp = ComputeTtfrf(ap, f);
  for (size_t i = 0; i < f.size(); ++i) {
    EXPECT_NEAR(std::abs(th.value[i] / tp.value[i] - 1.0), 0.0, 1e-9) << f[i] << " Hz";
  }
  // Disengaged (no normal force at t = 0), it carries nothing: the two halves are apart, and the
  // steady state says the mean torque finds no path.
  std::string open = ClutchRig(kHeld);
  open.replace(open.find("fn_max: 15 kN}"), 14, "fn_max: 15 kN, engagement: 0}");
  const Model m = LoadModelFromString(open, "open.yaml");
  EXPECT_THROW(Assembly(*m.network, m.parameters.values(), op), ComputationError);
}

// Held, the clutch must carry the mean torque without slipping: at fn_max 10 kN it holds
// 1.2 * 0.1 m * 0.12 * 10 kN = 144 N m < 150 N m, so the linear analysis has no steady state
// (the two sides would not turn at one speed); at 12.5 kN (180 N m) it has. Where the mean
// torque comes from a torque source instead of the operating point, the same.
TEST(Clutch, AHeldClutchThatCannotCarryTheMeanTorqueHasNoSteadyState) {
  const OperatingPoint op{1500 * kRpmToRadPerS, 150, 2};
  for (const bool source : {false, true}) {
    std::string weak = ClutchRig(kHeld, source ? "2 Nm" : "");
    weak.replace(weak.find("fn_max: 15 kN"), 13, "fn_max: 10 kN");
    const Model m = LoadModelFromString(weak, "weak.yaml");
    const OperatingPoint at = source ? OperatingPoint{op.speed_rad_s, 0, 0} : op;
    try {
      const Assembly a(*m.network, m.parameters.values(), at);
      ADD_FAILURE() << "a clutch holding 144 N m carried 150 N m";
    } catch (const ComputationError& e) {
      EXPECT_EQ(std::string(e.what()),
                fmt::format("weak.yaml: no steady state at 1500 rpm with {} Nm mean torque: clutch 'lock' would carry 150 Nm "
                            "and holds 144 Nm (peak cgeo mu fn): it slips, and its two sides would not turn at one speed; "
                            "raise its normal force or lower the torque it carries",
                            source ? 0 : 150));
    }
    weak.replace(weak.find("fn_max: 10 kN"), 13, "fn_max: 12.5 kN");
    const Model ok = LoadModelFromString(weak, "ok.yaml");
    EXPECT_NO_THROW(Assembly(*ok.network, ok.parameters.values(), at));
  }
  // Two in parallel split the torque in a way the rigid network leaves open: not checked (each
  // holds 144 N m; before the rank test the split came out as garbage and refused them).
  std::string twin = ClutchRig(kHeld);
  twin.replace(twin.find("fn_max: 15 kN"), 13, "fn_max: 10 kN");
  const std::string lock2 = "  lock2: {type: clutch, between: [hub, turbine], mu: 0.12, peak: 1.2, cgeo: 0.1 m, fn_max: 10 kN}\n";
  twin.insert(twin.find("  damper:"), lock2);
  const Model twins = LoadModelFromString(twin, "twin.yaml");
  const Assembly a(*twins.network, twins.parameters.values(), op);
  EXPECT_TRUE(a.holds_clutches());
  const Model pinned = LoadModelFromString(ClutchRig(kPinned), "pinned.yaml");
  const std::vector<double> f{5, 20, 80};
  const Ttfrf tt = ComputeTtfrf(a, f), tp = ComputeTtfrf(Assembly(*pinned.network, pinned.parameters.values(), op), f);
  for (size_t i = 0; i < f.size(); ++i) EXPECT_NEAR(std::abs(tt.value[i] / tp.value[i] - 1.0), 0.0, 1e-9) << f[i] << " Hz";
}

// An open operating point opens a lockup_clutch; a stick-slip clutch follows its engagement, so a
// point that is open where the clutch is the only lock-up is refused rather than run locked.
TEST(Clutch, AnOpenPointWithAStickSlipLockupIsRefused) {
  const Model m = LoadModelFromString(ClutchRig(kHeld), "held.yaml");
  OperatingPoint op{1500 * kRpmToRadPerS, 150, 2};
  op.clutch_open = true;
  try {
    const Assembly a(*m.network, m.parameters.values(), op);
    ADD_FAILURE() << "an open point ran with the clutch held";
  } catch (const ModelError& e) {
    EXPECT_EQ(std::string(e.what()),
              "held.yaml: the operating point is open (clutch: open) but no lockup_clutch opens: clutch 'lock' is a stick-slip "
              "clutch, which follows its engagement, not the point's clutch state (model the lock-up as a lockup_clutch, or "
              "give the open points a model with the clutch's engagement 0)");
  }
}

// In time, the simulation starts stuck at the held steady state, the clutch carrying the mean
// torque (break-away 1.2 * 0.1 m * 0.12 * 15 kN = 216 N m > 150 N m): under a 2 N m tone it
// stays stuck and moves as the pinned network; under a 200 N m tone the torque it would carry
// stuck (up to 245 N m) exceeds the break-away torque, and it slips.
TEST(Clutch, StartsStuckCarryingTheMeanTorqueAndSlipsUnderALargeTone) {
  const OperatingPoint op{1500 * kRpmToRadPerS, 0, 0};  // the source's mean torque loads it
  const Model held = LoadModelFromString(ClutchRig(kHeld, "2 Nm"), "held.yaml");
  const Model pinned = LoadModelFromString(ClutchRig(kPinned, "2 Nm"), "pinned.yaml");
  const Assembly ah(*held.network, held.parameters.values(), op), ap(*pinned.network, pinned.parameters.values(), op);
  Simulator sh(ah, Tight()), sp(ap, Tight());
  EXPECT_EQ(sh.assembly().nq(), sp.assembly().nq() + 1) << "the simulation lets the clutch slip";
  const std::vector<double> t = Times(0.5, 500);
  const auto rh = sh.Run(t, {"T_in", "T_out", "lock.tau", "lock.mode", "lock.w_rel"}, nullptr);
  const auto rp = sp.Run(t, {"T_in", "T_out"}, nullptr);
  // The two integrate different coordinates (the clutch's own, held by projection) at rtol
  // 1e-10: they agree to the integrator's error, 1e-8 of the 150 N m carried.
  for (size_t i = 0; i < t.size(); ++i) {
    EXPECT_NEAR(rh.values[0][i], rp.values[0][i], 1.5e-6) << t[i];
    EXPECT_NEAR(rh.values[1][i], rp.values[1][i], 1.5e-6) << t[i];
    EXPECT_EQ(rh.values[3][i], 0.0) << t[i];
    EXPECT_NEAR(rh.values[4][i], 0.0, 1e-10) << t[i];
  }
  EXPECT_NEAR(rh.values[2][0], 150.0, 1e-6) << "the clutch carries the mean torque at the start";
  EXPECT_EQ(rh.events, 0);

  const Model loud = LoadModelFromString(ClutchRig(kHeld, "200 Nm"), "loud.yaml");
  const Assembly al(*loud.network, loud.parameters.values(), op);
  Simulator sl(al, Tight());
  const std::vector<double> tf = Times(0.5, 50000);  // 10 us: the torque rises 0.2 N m a sample
  const auto rl = sl.Run(tf, {"lock.tau", "lock.mode", "lock.w_rel"}, nullptr);
  double slip = 0, tau_max = 0, tau_before = 0;
  size_t first_slip = tf.size();
  for (size_t i = 0; i < tf.size(); ++i) {
    slip = std::max(slip, std::abs(rl.values[2][i]));
    tau_max = std::max(tau_max, std::abs(rl.values[0][i]));
    const double mode = rl.values[1][i];
    if (mode != 0.0 && first_slip == tf.size()) first_slip = i;
    if (first_slip == tf.size()) tau_before = std::max(tau_before, std::abs(rl.values[0][i]));
    // sliding, it carries cgeo mu fn = 0.1 m * 0.12 * 15 kN = 180 N m, against the slip
    if (mode != 0.0) EXPECT_NEAR(rl.values[0][i], mode * 180.0, 1e-9) << tf[i];
  }
  ASSERT_LT(first_slip, tf.size()) << "it slipped";
  EXPECT_GT(rl.events, 1) << "it breaks away and sticks again";
  EXPECT_GT(slip, 1e-3);
  EXPECT_GT(tau_before, 216.0 - 0.5) << "stuck until the torque reaches the break-away torque";
  EXPECT_LE(tau_max, 216.0 * (1 + 1e-9)) << "never above the break-away torque";
  ASSERT_FALSE(rl.event_times.empty());
  EXPECT_NEAR(rl.event_times[0], tf[first_slip], 1e-5) << "the first event is the break-away";
}

// A stuck clutch beside configuration-dependent mass (a pendulum absorber on the turbine): the
// constraint torques take the mass matrix at the state, and the rig moves as the pinned one.
TEST(Clutch, StuckBesideAPendulumAbsorberMovesAsThePinnedNetwork) {
  const std::string cpa = "  cpa: {type: cpa, host: turbine, mass: 0.3 kg, count: 4, pivot_radius: 80 mm, order: 1.95, damping: 0.002 Nm s/rad}\n";
  const OperatingPoint op{1500 * kRpmToRadPerS, 0, 0};
  const Model held = LoadModelFromString(ClutchRig(kHeld + cpa, "2 Nm"), "held_cpa.yaml");
  const Model pinned = LoadModelFromString(ClutchRig(kPinned + cpa, "2 Nm"), "pinned_cpa.yaml");
  const Assembly ah(*held.network, held.parameters.values(), op), ap(*pinned.network, pinned.parameters.values(), op);
  ASSERT_TRUE(ah.has_configuration_mass());
  Simulator sh(ah, Tight()), sp(ap, Tight());
  const std::vector<double> t = Times(0.3, 300);
  const auto rh = sh.Run(t, {"T_in", "T_out", "cpa.psi", "lock.mode"}, nullptr);
  const auto rp = sp.Run(t, {"T_in", "T_out", "cpa.psi"}, nullptr);
  // Different coordinates at rtol 1e-10 (as above): to 2e-8 of the 150 N m carried.
  for (size_t i = 0; i < t.size(); ++i) {
    EXPECT_NEAR(rh.values[0][i], rp.values[0][i], 3e-6) << t[i];
    EXPECT_NEAR(rh.values[1][i], rp.values[1][i], 3e-6) << t[i];
    EXPECT_NEAR(rh.values[2][i], rp.values[2][i], 1e-9) << t[i];
    EXPECT_EQ(rh.values[3][i], 0.0) << t[i];
  }
}

// A torque that just exceeds the break-away torque (peak 1: 3.00001 N m against 3 N m, a 5 Hz
// sine on J = 0.07): each half cycle the clutch breaks away, creeps, and sticks again. A slide
// starts from w_rel = 0 exactly and stops only past zero by a margin (10 atol_speed), so
// round-off can neither stop it nor start it on the wrong side (where friction would drive the
// slip away): on every output grid the speed stays within 1e-6 rad/s (the creep: the excess
// torque is 1e-5 N m for ~1 ms). With 100 samples a second or more the events are the same 20
// (a break-away and a stick each half cycle; 10 for the freewheel, which holds the reverse
// half cycles); sampled twice a second, CVODE's steps are long
// enough to pass over the 1 ms excursion (root finding sees a sign change only at a step's end),
// which changes nothing above 1e-6 rad/s. The freewheel never turns backwards by more than the
// stop margin.
TEST(Clutch, BreakAwayAtTheLimitCreepsAndSticksWhateverTheOutputGrid) {
  for (const char* type : {"clutch", "one_way_clutch"}) {
    const Model m = LoadModelFromString(std::string("model: gr\nnodes:\n  J1: {inertia: 0.07 kg m^2}\nelements:\n  c: {type: ") + type +
                                            ", between: [J1, ground], mu: 0.3, fn_max: 10 N}\n"
                                            "  drive: {type: torque_source, node: J1, tones: [{frequency: 5 Hz, amplitude: 3.00001 Nm}]}\n",
                                        "gr.yaml");
    const Assembly a(*m.network, m.parameters.values(), {});
    std::vector<size_t> events;
    for (int n : {2, 100, 200, 1000, 20000}) {
      Simulator sim(a);
      sim.ResetToInitialConditions();
      const auto r = sim.Run(Times(1.0, n), {"J1.w", "c.tau"}, nullptr);
      for (size_t i = 0; i < r.time_s.size(); ++i) {
        EXPECT_LT(std::abs(r.values[0][i]), 1e-6) << type << ", " << n << " samples, t = " << r.time_s[i];
        // at most the break-away torque forward; the freewheel holds any reverse torque
        const bool one_way = std::string(type) == "one_way_clutch";
        EXPECT_LE(one_way ? r.values[1][i] : std::abs(r.values[1][i]), 3.0 * (1 + 1e-9)) << type;
        if (one_way) EXPECT_GE(r.values[0][i], -10 * SpeedTolerance(SimulationOptions{}) * (1 + 1e-6)) << "a freewheel never turns backwards";
      }
      if (n >= 100) events.push_back(r.event_times.size());
    }
    // a break-away and a stick each half cycle; the freewheel only in the forward half cycles
    const size_t expected = std::string(type) == "one_way_clutch" ? 10u : 20u;
    for (size_t k = 0; k < events.size(); ++k) EXPECT_EQ(events[k], expected) << type << ": the events depend on the output grid";
  }
}

// Engagement from zero while slipping: a flywheel (J = 0.5, 10 rad/s) on a clutch to ground whose
// normal force ramps from 0 at 0.5 s to fn_max at 1 s (sliding torque up to T = 2 N m). It does
// not lock as it engages (it slips at 10 rad/s): the torque rises with the ramp,
//   w = 10 - (T / J) (t - 0.5)^2 / (2 * 0.5) on [0.5, 1],  then 9 - (T / J) (t - 1) to the stop
// at 3.25 s, stuck from there.
TEST(Clutch, EngagingWhileSlippingFollowsTheNormalForceRampFromZero) {
  const std::vector<double> t = Times(4.0, 400);
  const auto r = FreeRun(
      "model: engage\n"
      "nodes:\n  fly: {inertia: 0.5 kg m^2, speed: 10 rad/s}\n"
      "elements:\n"
      "  brake: {type: clutch, between: [fly, ground], mu: 0.5, cgeo: 1 m, fn_max: 4 N,\n"
      "          engagement: [{type: ramp, height: 1, duration: 0.5 s, start: 0.5 s}]}\n",
      "engage.yaml", t, {"fly.w", "brake.mode", "brake.tau"});
  const double J = 0.5, T = 2, ts = 3.25;
  for (size_t i = 0; i < t.size(); ++i) {
    const double x = t[i];
    const double w = x <= 0.5 ? 10.0 : x <= 1.0 ? 10.0 - (T / J) * (x - 0.5) * (x - 0.5) : x < ts ? 9.0 - (T / J) * (x - 1.0) : 0.0;
    EXPECT_NEAR(r.values[0][i], w, 1e-7) << "w at " << x << " s";
    if (x < 0.5 - 1e-9) EXPECT_EQ(r.values[1][i], 2.0) << "disengaged at " << x;
    if (x > 0.5 + 1e-9 && x < ts - 1e-6) EXPECT_EQ(r.values[1][i], 1.0) << "sliding at " << x;
    if (x > ts + 1e-6) EXPECT_EQ(r.values[1][i], 0.0) << "stuck at " << x;
  }
  // State events: the engagement (its margin crosses zero just after the ramp's corner) and the stop.
  ASSERT_EQ(r.event_times.size(), 2u);
  EXPECT_NEAR(r.event_times[0], 0.5, 1e-9);
  EXPECT_NEAR(r.event_times[1], ts, 1e-9);
}

// Sampled without integrating (Run at the current time only), the modes are already chosen: an
// engaged clutch carries the mean torque, a disengaged one reads free.
TEST(Clutch, ModesAreChosenBeforeTheFirstSample) {
  const std::string yaml =
      "model: first_sample\n"
      "nodes:\n  a: {inertia: 1 kg m^2}\n  b: {inertia: 1 kg m^2}\n  c: {inertia: 1 kg m^2}\n"
      "elements:\n"
      "  k: {type: spring, between: [b, ground], stiffness: 1000 Nm/rad}\n"
      "  drive: {type: torque_source, node: a, mean: 3 Nm}\n"
      "  lock: {type: clutch, between: [a, b], mu: 0.5, fn_max: 100 N}\n"
      "  open: {type: clutch, between: [b, c], mu: 0.5, fn_max: 100 N, engagement: 0}\n"
      "  kc: {type: spring, between: [c, ground], stiffness: 1000 Nm/rad}\n";
  const Model m = LoadModelFromString(yaml, "first_sample.yaml");
  const Assembly a(*m.network, m.parameters.values(), {});
  Simulator sim(a, Tight());
  const std::vector<double> t0 = {0.0};
  const auto r = sim.Run(t0, {"lock.tau", "lock.mode", "open.mode"}, nullptr);
  EXPECT_NEAR(r.values[0][0], 3.0, 1e-12);
  EXPECT_EQ(r.values[1][0], 0.0);
  EXPECT_EQ(r.values[2][0], 2.0);
  // After SetState, the same.
  sim.SetState(sim.State(), 0.0);
  const auto r2 = sim.Run(t0, {"lock.tau", "lock.mode", "open.mode"}, nullptr);
  EXPECT_NEAR(r2.values[0][0], 3.0, 1e-12);
  EXPECT_EQ(r2.values[2][0], 2.0);
}

// The simulation's coordinates with the clutches free keep the held steady state: every node's
// mean speed and angle, also those the steady state solves (an open converter's pump side). A
// tail inertia clutched to converter A's turbine at SR ~0.8.
TEST(Clutch, FreeCoordinatesKeepTheHeldSteadyStateBehindAConverter) {
  std::ifstream in(std::string(TTFIT_SOURCE_DIR) + "/configs/models/open_tc_a.yaml");
  std::stringstream ss;
  ss << in.rdbuf();
  std::string text = ss.str();
  text.replace(text.find("\nnodes:\n"), 8, "\nnodes:\n  tail: {inertia: 0.02 kg m^2}\n");
  text.replace(text.find("\nelements:\n"), 11,
               "\nelements:\n  tail_lock: {type: clutch, between: [tail, turbine], mu: 0.1, cgeo: 0.1 m, fn_max: 20 kN}\n");
  const Model m = LoadModelFromString(text, "open_tc_a_tail.yaml");
  const OperatingPoint op{1319 * kRpmToRadPerS, 75, 1};
  const Assembly held(*m.network, m.parameters.values(), op);
  ASSERT_TRUE(held.holds_clutches());
  const Assembly free = held.WithClutchesFree();
  EXPECT_EQ(free.nq(), held.nq() + 1);
  const Eigen::VectorXd th = held.T() * held.q0(), tf = free.T() * free.q0();
  for (int c = 0; c < m.network->num_coords(); ++c) {
    EXPECT_EQ(free.mean_speed()[c], held.mean_speed()[c]) << m.network->CoordName(c);
    EXPECT_NEAR(tf[c], th[c], 1e-12 * (1 + std::abs(th[c]))) << m.network->CoordName(c);
  }
  const int pump = *m.network->FindNode("pump"), turbine = *m.network->FindNode("turbine");
  EXPECT_LT(held.mean_speed()[turbine] / held.mean_speed()[pump], 0.95) << "the converter slips";
  // And the simulation starts at rest there: 0.2 s later, under the mean torque alone, the input
  // torque is still the mean.
  Simulator sim(held, Tight());
  const std::vector<double> t = {0.0, 0.1, 0.2};
  const auto r = sim.Run(t, {"T_in", "tail_lock.mode"}, [](double) { return 75.0; });
  for (size_t i = 0; i < t.size(); ++i) {
    EXPECT_NEAR(r.values[0][i], 75.0, 1e-6) << t[i];
    EXPECT_EQ(r.values[1][i], 0.0) << t[i];
  }
}

TEST(Clutch, BadSetupsGetOneLineErrors) {
  const auto expect_error = [](const std::string& yaml, const std::string& what) {
    try {
      const Model m = LoadModelFromString(yaml, "bad.yaml");
      const Assembly a(*m.network, m.parameters.values(), {});
      SimulationOptions o;
      o.integrator = Integrator::FixedRk4;
      Simulator sim(a, o);
      sim.ResetToInitialConditions();
      sim.Run(Times(0.1, 2), {"a.w"}, nullptr);
      FAIL() << "accepted: " << yaml;
    } catch (const std::exception& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find(what), std::string::npos) << msg;
      EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
    }
  };
  // A flywheel on an engaged brake under a static torque: held, the brake would fix every
  // coordinate, so the steady state leaves it free, and the error names it and says so.
  expect_error("model: brake\nnodes:\n  a: {inertia: 1 kg m^2}\nelements:\n  drive: {type: torque_source, node: a, mean: 3 Nm}\n"
               "  brake: {type: clutch, between: [a, ground], mu: 0.3, fn_max: 100 N}\n",
               "clutch 'brake' carries no torque in the steady state: held, the clutches would fix every coordinate");
  const std::string head = "model: bad\nnodes:\n  a: {inertia: 1 kg m^2}\n  b: {inertia: 1 kg m^2}\nelements:\n"
                           "  drive: {type: torque_source, node: a, tones: [{frequency: 5 Hz, amplitude: 1 Nm}]}\n";
  expect_error(head + "  c: {type: clutch, between: [a, b], mu: 0.3, peak: 0.8, fn_max: 1 N}\n", "peak: must be >= 1");
  expect_error(head + "  c: {type: clutch, between: [a, b], mu: -0.3, fn_max: 1 N}\n", "elements.c.mu");
  expect_error(head + "  c: {type: clutch, between: [a, b], mu: 0.3, fn_max: 1 N}\nsensors:\n  T: {torque_of: c}\n",
               "'c' is a stick-slip clutch: stuck, it carries a constraint torque no sensor reads");
  expect_error(head + "  c: {type: clutch, between: [a, b], mu: 0.3, fn_max: 1 N}\n", "fixed-step RK4 cannot switch");
  // The linear analysis refuses a one-way clutch by name (stuck or overrunning depends on the
  // torque's sign).
  const Model m = LoadModelFromString(head + "  c: {type: one_way_clutch, between: [a, b], mu: 0.3, fn_max: 1 N}\n"
                                             "  k: {type: spring, between: [b, ground], stiffness: 100 Nm/rad}\n",
                                      "linear.yaml");
  try {
    const Assembly a(*m.network, m.parameters.values(), {});
    (void)ComputeStateSpace(a);
    FAIL() << "the linear analysis took a one-way clutch";
  } catch (const ModelError& e) {
    EXPECT_NE(std::string(e.what()).find("one_way_clutch 'c': the linear analysis does not take a one-way clutch"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace ttfit::models
