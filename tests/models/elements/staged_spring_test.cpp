// Staged spring: piecewise-linear torque law and the preloaded linearisation.
//
//   T_mean -> [J1] --staged(17|40 Nm/deg, knee 6 deg, stop 12 deg)-- [J2] --k2-- ground
//
//   torque ^            /  stop (+2000 Nm/deg)
//          |        ___/   40 Nm/deg
//          |   ___/        17 Nm/deg
//          +--/--------> deflection
#include "models/assembly.hpp"
#include "models/elements/staged_spring.hpp"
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
    "  J2: {inertia: 0.08 kg m^2}\n"
    "elements:\n"
    "  damper: {type: staged_spring, between: [J1, J2], stiffness: [17 Nm/deg, 40 Nm/deg], knees: [6 deg], "
    "stop: {angle: 12 deg, stiffness: 2000 Nm/deg}}\n"
    "  k2: {type: spring, between: [J2, ground], stiffness: 100000 Nm/rad}\n"
    "excitation: {node: J1}\n"
    "sensors:\n"
    "  T_out: {torque_of: k2}\n"
    "ttfrf: {output: T_out}\n";

constexpr double kNmPerDeg = 180.0 / kPi;

TEST(StagedSpring, TorqueAndSlopeAtSampleDeflections) {
  const Model model = LoadModelFromString(kModel, "ss.yaml");
  const auto& p = model.parameters;
  EXPECT_NEAR(p.Get("damper.stiffness[0]"), 17 * kNmPerDeg, 1e-9);
  EXPECT_NEAR(p.Get("damper.stiffness[1]"), 40 * kNmPerDeg, 1e-9);
  EXPECT_NEAR(p.Get("damper.knees[0]"), 6 * kDegToRad, 1e-15);
  EXPECT_NEAR(p.Get("damper.stop.angle"), 12 * kDegToRad, 1e-15);
  EXPECT_NEAR(p.Get("damper.stop.stiffness"), 2000 * kNmPerDeg, 1e-6);
  const auto* sp = dynamic_cast<const StagedSpring*>(model.network->elements[0].get());
  ASSERT_NE(sp, nullptr);
  const double* v = p.values().data();
  struct Case { double deg, torque, slope_per_deg; };
  // 3 deg: 17*3; 8 deg: 17*6 + 40*2; 13 deg: 17*6 + 40*6 + (40+2000)*1.
  for (const Case& c : {Case{3, 51, 17}, Case{8, 182, 40}, Case{13, 2382, 2040}, Case{-8, -182, 40}, Case{0, 0, 17}}) {
    EXPECT_NEAR(sp->Torque(v, c.deg * kDegToRad), c.torque, 1e-9) << c.deg;
    EXPECT_NEAR(sp->Slope(v, c.deg * kDegToRad), c.slope_per_deg * kNmPerDeg, 1e-9) << c.deg;
    // The exact tangent agrees with a central difference of the torque away from the knees.
    const double h = 1e-7;
    EXPECT_NEAR((sp->Torque(v, c.deg * kDegToRad + h) - sp->Torque(v, c.deg * kDegToRad - h)) / (2 * h),
                sp->Slope(v, c.deg * kDegToRad), 1e-4 * sp->Slope(v, c.deg * kDegToRad));
  }
}

TEST(StagedSpring, SteadyStateSlopeSwitchesAtTheKneeTorque) {
  // Knee torque 17 Nm/deg * 6 deg = 102 Nm: below it the linearised stiffness is the first
  // stage, above it the second.
  const Model model = LoadModelFromString(kModel, "ss.yaml");
  for (double Tm : {50.0, 101.0, 103.0, 150.0, -150.0}) {
    OperatingPoint op;
    op.mean_torque_Nm = Tm;
    const Assembly a(*model.network, model.parameters.values(), op);
    const double defl = a.q0()[0] - a.q0()[1];
    const double expect_deg = std::abs(Tm) <= 102 ? std::abs(Tm) / 17.0 : 6.0 + (std::abs(Tm) - 102) / 40.0;
    EXPECT_NEAR(std::abs(defl) / kDegToRad, expect_deg, 1e-8) << Tm;
    const Eigen::VectorXd zero = Eigen::VectorXd::Zero(a.nq());
    const auto tan = a.ComputeTangent(0, a.q0().data(), zero.data(), a.z0().data(), true);
    const double k = tan.K(0, 0);  // J1 row: only the staged spring acts on J1
    EXPECT_NEAR(k / kNmPerDeg, std::abs(Tm) < 102 ? 17.0 : 40.0, 1e-9) << Tm;
  }
}

}  // namespace
}  // namespace ttfit::models
