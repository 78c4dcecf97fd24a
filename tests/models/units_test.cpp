// Units as engineers write them: physics.md's table of conversions.
#include "models/units.hpp"

#include <gtest/gtest.h>

namespace ttfit::models {
namespace {

TEST(Units, ConversionsOfPhysicsTable) {
  EXPECT_NEAR(ParseQuantity("1 Nm/deg", Quantity::Stiffness), 57.29577951308232, 1e-12);
  EXPECT_NEAR(ParseQuantity("17 Nm/deg", Quantity::Stiffness), 17 * 180 / kPi, 1e-9);
  EXPECT_NEAR(ParseQuantity("1 Nm/rpm", Quantity::Damping), 60 / (2 * kPi), 1e-12);  // 9.5493
  EXPECT_NEAR(ParseQuantity("0.05 Nm/rpm", Quantity::Damping), 0.477464829, 1e-9);
  EXPECT_NEAR(ParseQuantity("1500 rpm", Quantity::AngularSpeed), 157.07963267948966, 1e-12);
  EXPECT_NEAR(ParseQuantity("70 Hz", Quantity::AngularSpeed), 439.822971502571, 1e-9);
  EXPECT_EQ(ParseQuantity("0.07 kg m^2", Quantity::Inertia), 0.07);
  EXPECT_EQ(ParseQuantity("0.07 kg*m^2", Quantity::Inertia), 0.07);
  EXPECT_EQ(ParseQuantity("0.18 N m s/rad", Quantity::Damping), 0.18);
  EXPECT_EQ(ParseQuantity("0.18 Nms/rad", Quantity::Damping), 0.18);
  EXPECT_NEAR(ParseQuantity("90 deg", Quantity::Angle), kPi / 2, 1e-15);
  EXPECT_EQ(ParseQuantity("42", Quantity::Stiffness), 42.0);  // a bare number is SI
  EXPECT_EQ(ParseQuantity(" 1e3 Nm ", Quantity::Torque), 1000.0);
  EXPECT_NEAR(FromSi(ParseQuantity("22.6 Nm/deg", Quantity::Stiffness), "Nm/deg", Quantity::Stiffness), 22.6, 1e-12);
}

TEST(Units, RejectsUnknownAndWrongKind) {
  EXPECT_THROW(ParseQuantity("3 furlong", Quantity::Length), std::invalid_argument);
  EXPECT_THROW(ParseQuantity("3 rpm", Quantity::Stiffness), std::invalid_argument);
  EXPECT_THROW(ParseQuantity("abc", Quantity::Torque), std::invalid_argument);
  EXPECT_THROW(ParseQuantity("", Quantity::Torque), std::invalid_argument);
}

}  // namespace
}  // namespace ttfit::models
