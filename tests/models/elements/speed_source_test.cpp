// Speed source: a stiff critically damped servo to a reference motion.
//
//   T_mean -> [J1] --k-- [J2 <- speed source (Omega + A sin(2 pi f t))]
#include "models/assembly.hpp"
#include "models/elements/speed_source.hpp"
#include "models/linear.hpp"
#include "models/model_loader.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace ttfit::models {
namespace {

const char* kModel =
    "model: ss\n"
    "nodes:\n"
    "  J1: {inertia: 0.05 kg m^2}\n"
    "  J2: {inertia: 0.5 kg m^2}\n"
    "elements:\n"
    "  k: {type: spring, between: [J1, J2], stiffness: 1000 Nm/rad}\n"
    "  motor: {type: speed_source, node: J2, bandwidth: 1000 Hz, tones: [{frequency: 10 Hz, amplitude: 50 rpm, phase: 30 deg}]}\n"
    "excitation: {node: J1}\n"
    "sensors:\n"
    "  S2: {speed_of: J2}\n"
    "  T_k: {torque_of: k}\n"
    "ttfrf: {output: T_k}\n"
    "operating: {speed_node: J2}\n";

TEST(SpeedSource, ServoGainsFromInertiaAndBandwidth) {
  const Model model = LoadModelFromString(kModel, "ss.yaml");
  const double wb = 2 * kPi * 1000;
  EXPECT_NEAR(model.parameters.Get("motor.stiffness"), 0.5 * wb * wb, 1e-6);
  EXPECT_NEAR(model.parameters.Get("motor.damping"), 2 * 0.5 * wb, 1e-9);
  const auto& src = dynamic_cast<const SpeedSource&>(*model.network->elements[1]);
  const double* p = model.parameters.values().data();
  const double A = 50 * kRpmToRadPerS;
  for (double t : {0.0, 0.013, 0.071}) {
    EXPECT_NEAR(src.SpeedOffset(p, t), A * std::sin(2 * kPi * 10 * t + kPi / 6), 1e-12);
    const double h = 1e-6;  // the angle reference integrates the speed reference
    EXPECT_NEAR((src.AngleOffset(p, t + h) - src.AngleOffset(p, t - h)) / (2 * h), src.SpeedOffset(p, t), 1e-7);
  }
  EXPECT_EQ(src.AngleOffset(p, 0.0), 0.0);
}

TEST(SpeedSource, AbsorbsMeanTorqueAndHoldsTheNode) {
  const Model model = LoadModelFromString(kModel, "ss.yaml");
  OperatingPoint op;
  op.speed_rad_s = 1200 * kRpmToRadPerS;
  op.mean_torque_Nm = 50;
  op.amplitude_Nm = 10;
  const Assembly a(*model.network, model.parameters.values(), op);
  const double ks = model.parameters.Get("motor.stiffness");
  EXPECT_NEAR(a.q0()[0] - a.q0()[1], 50.0 / 1000.0, 1e-9);
  EXPECT_NEAR(a.q0()[1], 50.0 / ks, 1e-12);
  EXPECT_NEAR(a.mean_speed()[1], op.speed_rad_s, 1e-12);
  // Linear response: J1 on the spring against a (nearly) fixed J2: resonance at
  // sqrt(k/J1)/(2 pi) = 22.5 Hz; the torque ratio is k/(k - w^2 J1) to within the servo's
  // compliance (1000 / k_s ~ 5e-5).
  const std::vector<double> f = {5, 15, 40};
  const Ttfrf t = ComputeTtfrf(a, f);
  for (size_t i = 0; i < f.size(); ++i) {
    const double w = 2 * kPi * f[i];
    EXPECT_NEAR(std::abs(t.value[i]) / std::abs(1000.0 / (1000.0 - w * w * 0.05)), 1.0, 2e-4) << f[i];
  }
}

}  // namespace
}  // namespace ttfit::models
