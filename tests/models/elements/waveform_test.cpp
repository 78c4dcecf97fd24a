// Source waveforms (models/waveform.hpp, Modelica.Blocks.Sources semantics): each kind's value
// and its exact integral against quadrature; a torque ramp on a free inertia against the closed
// form of its speed and angle; a speed source's run-up (a ramp of its reference speed) followed
// by the node; bad waveforms refused in one line (the virtual test's refusal of a source that is
// not periodic: tests/estimation/virtual_test/aperiodic_source_test.cpp).
#include "models/assembly.hpp"
#include "models/config_node.hpp"
#include "models/error.hpp"
#include "models/model_loader.hpp"
#include "models/simulation/simulator.hpp"
#include "models/elements/speed_source.hpp"
#include "models/waveform.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

namespace ttfit::models {
namespace {

// The list as a source's `waveforms:` key holds it.
std::vector<Waveform> Parse(const std::string& list, Quantity q = Quantity::Torque, bool offsets = true) {
  std::string yaml = "waveforms:\n";
  for (size_t a = 0, b; a < list.size(); a = b + 1) {
    b = list.find('\n', a);
    if (b == std::string::npos) b = list.size();
    yaml += "  " + list.substr(a, b - a) + "\n";
  }
  return ParseWaveforms(ConfigNode::LoadString(yaml, "w.yaml").Child("waveforms"), q, offsets);
}

TEST(Waveform, ValuesAndExactIntegralsOfEveryKind) {
  const auto w = Parse(
      "- {type: ramp, height: 10 Nm, duration: 1 s, start: 0.5 s, offset: 2 Nm}\n"
      "- {type: step, height: -3 Nm, start: 1.2 s}\n"
      "- {type: sine, amplitude: 4 Nm, frequency: 2 Hz, phase: 30 deg, start: 0.3 s, offset: 1 Nm}\n"
      "- {type: table, time: [0.2 s, 1 s, 2.5 s], value: [1 Nm, 5 Nm, -2 Nm]}\n");
  ASSERT_EQ(w.size(), 4u);
  // Modelica's definitions at chosen times
  EXPECT_DOUBLE_EQ(w[0].Value(0.4), 2.0);
  EXPECT_DOUBLE_EQ(w[0].Value(1.0), 2.0 + 5.0);
  EXPECT_DOUBLE_EQ(w[0].Value(3.0), 12.0);
  EXPECT_DOUBLE_EQ(w[1].Value(1.1), 0.0);
  EXPECT_DOUBLE_EQ(w[1].Value(1.2), -3.0);
  EXPECT_DOUBLE_EQ(w[2].Value(0.2), 1.0);
  EXPECT_NEAR(w[2].Value(0.55), 1.0 + 4.0 * std::sin(2 * kPi * 2 * 0.25 + kPi / 6), 1e-12);
  EXPECT_DOUBLE_EQ(w[3].Value(0.0), 1.0);
  EXPECT_DOUBLE_EQ(w[3].Value(0.6), 3.0);
  EXPECT_DOUBLE_EQ(w[3].Value(1.75), 1.5);
  EXPECT_DOUBLE_EQ(w[3].Value(9.0), -2.0);
  // the integrals against the midpoint rule on 2e6 intervals (the steps make it first order:
  // 2e-6 of a jump of 3 over 3 s)
  for (const auto& x : w) {
    for (double t : {0.1, 0.7, 1.3, 3.0}) {
      const int n = 2000000;
      double q = 0;
      for (int i = 0; i < n; ++i) q += x.Value((i + 0.5) * t / n) * t / n;
      EXPECT_NEAR(x.Integral(t), q, 1e-5) << "kind " << static_cast<int>(x.kind) << ", t = " << t;
    }
  }
  EXPECT_NEAR(WaveformsValue(w, 1.3), w[0].Value(1.3) + w[1].Value(1.3) + w[2].Value(1.3) + w[3].Value(1.3), 1e-12);
}

//   torque ramp 0 -> 10 Nm over 0.5 .. 1.5 s on a free inertia J = 0.1 kg m^2, from rest:
//   w = (1/J) int tau, theta = (1/J) int int tau (closed form below)
TEST(Waveform, TorqueRampOnAFreeInertiaGivesTheClosedFormMotion) {
  const Model model = LoadModelFromString(
      "model: ramp\n"
      "nodes:\n  m: {inertia: 0.1 kg m^2}\n"
      "elements:\n"
      "  drive: {type: torque_source, node: m, waveforms: [{type: ramp, height: 10 Nm, duration: 1 s, start: 0.5 s}]}\n",
      "ramp.yaml");
  const Assembly a(*model.network, model.parameters.values(), {});
  Simulator sim(a);
  sim.ResetToSteadyState();
  std::vector<double> t;
  for (int i = 0; i <= 250; ++i) t.push_back(0.01 * i);
  const auto r = sim.Run(t, {"m.phi", "m.w"}, nullptr);
  const double J = 0.1;
  for (size_t i = 0; i < t.size(); ++i) {
    const double x = t[i];
    double w = 0, th = 0;
    if (x > 1.5) {
      w = (5.0 + 10.0 * (x - 1.5)) / J;
      th = (5.0 / 3.0 + 5.0 * (x - 1.5) + 5.0 * (x - 1.5) * (x - 1.5)) / J;
    } else if (x > 0.5) {
      w = 5.0 * (x - 0.5) * (x - 0.5) / J;
      th = 5.0 / 3.0 * std::pow(x - 0.5, 3) / J;
    }
    EXPECT_NEAR(r.values[1][i], w, 1e-5 * (1 + std::abs(w))) << "w at " << x << " s";
    EXPECT_NEAR(r.values[0][i], th, 1e-5 * (1 + std::abs(th))) << "angle at " << x << " s";
  }
}

//   speed source on J2 ramps its reference from 1000 rpm by +600 rpm over 1 s (a run-up),
//   J1 hangs on a spring: the node follows the reference within the servo's lag
TEST(Waveform, SpeedSourceRunUpIsFollowed) {
  const Model model = LoadModelFromString(
      "model: runup\n"
      "nodes:\n  J1: {inertia: 0.05 kg m^2}\n  J2: {inertia: 0.5 kg m^2}\n"
      "elements:\n"
      "  k: {type: spring_damper, between: [J1, J2], stiffness: 1000 Nm/rad, damping: 2 Nm s/rad}\n"
      "  motor: {type: speed_source, node: J2, bandwidth: 1000 Hz,\n"
      "          waveforms: [{type: ramp, height: 600 rpm, duration: 1 s, start: 0.2 s}]}\n"
      "operating: {speed_node: J2}\n",
      "runup.yaml");
  const Assembly a(*model.network, model.parameters.values(), {1000 * kRpmToRadPerS, 0, 0});
  Simulator sim(a);
  sim.ResetToSteadyState();
  std::vector<double> t;
  for (int i = 0; i <= 150; ++i) t.push_back(0.01 * i);
  const auto r = sim.Run(t, {"J2.w", "J1.w", "motor.w_ref"}, nullptr);
  for (size_t i = 0; i < t.size(); ++i) {
    const double ref = (1000 + 600 * std::clamp((t[i] - 0.2) / 1.0, 0.0, 1.0)) * kRpmToRadPerS;
    EXPECT_NEAR(r.values[2][i], ref, 1e-9 * ref) << t[i];
    // the servo (critically damped at 1 kHz, to the reference angle too) follows the ramp
    EXPECT_NEAR(r.values[0][i], ref, 2e-3 * ref) << t[i];
  }
  // after the ramp the spring's inertia settles at the new speed
  EXPECT_NEAR(r.values[1].back(), 1600 * kRpmToRadPerS, 0.02 * 1600 * kRpmToRadPerS);
}

// A speed source whose waveforms are under way at t = 0 (a ramp started at -0.5 s, a table):
// the reference starts at the mean speed (the change from t = 0), its angle offset starts at 0
// and its derivative is the speed offset (central differences).
TEST(Waveform, SpeedSourceReferenceIsTheChangeFromTheStartAndItsAngleItsIntegral) {
  const Model model = LoadModelFromString(
      "model: runup\n"
      "nodes:\n  J2: {inertia: 0.5 kg m^2}\n"
      "elements:\n"
      "  motor: {type: speed_source, node: J2,\n"
      "          waveforms: [{type: ramp, height: 600 rpm, duration: 1 s, start: -0.5 s},\n"
      "                      {type: table, time: [-1 s, 0.3 s, 0.8 s], value: [100 rpm, 250 rpm, -50 rpm]}]}\n"
      "operating: {speed_node: J2}\n",
      "runup.yaml");
  const auto& src = dynamic_cast<const SpeedSource&>(*model.network->elements[0]);
  const double* p = model.parameters.values().data();
  EXPECT_EQ(src.SpeedOffset(p, 0.0), 0.0);
  EXPECT_EQ(src.AngleOffset(p, 0.0), 0.0);
  const double h = 1e-5;
  for (double t : {0.1, 0.35, 0.45, 0.7, 1.2}) {  // away from the knots (0.3, 0.5, 0.8 s)
    const double d = (src.AngleOffset(p, t + h) - src.AngleOffset(p, t - h)) / (2 * h);
    EXPECT_NEAR(d, src.SpeedOffset(p, t), 1e-6 * 600 * kRpmToRadPerS) << t;
  }
  // at 0.7 s: the ramp's 600 rpm (ended at 0.5 s) and the table's 250 - 300 (0.4 / 0.5) = 10 rpm,
  // less their values at 0 (300 rpm and 100 + 150 (1 / 1.3) rpm)
  EXPECT_NEAR(src.SpeedOffset(p, 0.7), (600 + 10 - 300 - (100 + 150 / 1.3)) * kRpmToRadPerS, 1e-9);
}

TEST(Waveform, BadWaveformsAreRefusedInOneLine) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"- {type: ramp, height: 1 Nm, duration: 0 s}", "must be > 0 s (a ramp of no duration is a step)"},
      {"- {type: pulse, height: 1 Nm}", "unknown waveform 'pulse' (ramp, step, sine or table)"},
      {"- {type: table, time: [0 s, 1 s], value: [1 Nm]}", "has 1 values for 2 times"},
      {"- {type: table, time: [0 s, 0 s], value: [1 Nm, 2 Nm]}", "must rise: time 2 is not after time 1"},
      {"- {type: step, height: 1 Nm, width: 2 s}", "width"},
      {"- {type: sine, amplitude: 1 Nm, frequency: 0 Hz}", "must be > 0 Hz"},
  };
  try {  // a speed source's waveforms are changes from t = 0: an offset would cancel
    Parse("- {type: step, height: 100 rpm, offset: 50 rpm}", Quantity::AngularSpeed, false);
    ADD_FAILURE() << "a speed source's offset was accepted";
  } catch (const ModelError& e) {
    EXPECT_NE(std::string(e.what()).find("offset: not for a speed source"), std::string::npos) << e.what();
  }
  for (const auto& [yaml, what] : cases) {
    try {
      Parse(yaml);
      ADD_FAILURE() << yaml << " was accepted";
    } catch (const ModelError& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find("w.yaml"), std::string::npos) << msg;
      EXPECT_NE(msg.find(what), std::string::npos) << msg;
      EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
    }
  }
}

}  // namespace
}  // namespace ttfit::models
