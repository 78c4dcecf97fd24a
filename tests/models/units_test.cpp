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
  EXPECT_EQ(ParseQuantity("8 kN", Quantity::Force), 8000.0);  // a clutch's normal force
  EXPECT_EQ(ParseQuantity("20 N", Quantity::Force), 20.0);
  EXPECT_THROW(ParseQuantity("20 Nm", Quantity::Force), std::invalid_argument);
}

TEST(Units, RejectsUnknownAndWrongKind) {
  EXPECT_THROW(ParseQuantity("3 furlong", Quantity::Length), std::invalid_argument);
  EXPECT_THROW(ParseQuantity("3 rpm", Quantity::Stiffness), std::invalid_argument);
  EXPECT_THROW(ParseQuantity("abc", Quantity::Torque), std::invalid_argument);
  EXPECT_THROW(ParseQuantity("", Quantity::Torque), std::invalid_argument);
}

// Only finite decimals within the quantity's sane SI range (docs/model_format.md, "Numbers and
// ranges"): the bounds themselves and 0 are accepted, the next value past them is not.
TEST(Units, RefusesNonFiniteHexOverflowAndOutOfRange) {
  for (const char* text : {"nan Nm/rad", "inf Nm/rad", "-infinity Nm/rad", "0x1p10 Nm/rad", "1e999 Nm/rad",
                           "1e307 kNm/rad", "1.000001e9 Nm/rad", "1e-310 Nm/rad"}) {
    EXPECT_THROW(ParseQuantity(text, Quantity::Stiffness), std::invalid_argument) << text;
  }
  EXPECT_EQ(ParseQuantity("1e9 Nm/rad", Quantity::Stiffness), 1e9);
  EXPECT_EQ(ParseQuantity("-1e9 Nm/rad", Quantity::Stiffness), -1e9);  // signs are the loaders' business
  EXPECT_EQ(ParseQuantity("0 Nm/rad", Quantity::Stiffness), 0.0);
  EXPECT_EQ(ParseQuantity("1e-9 kg m^2", Quantity::Inertia), 1e-9);
  EXPECT_EQ(ParseQuantity("1e4 kg m^2", Quantity::Inertia), 1e4);
  EXPECT_THROW(ParseQuantity("0.9e-9 kg m^2", Quantity::Inertia), std::invalid_argument);
  EXPECT_THROW(ParseQuantity("1e-308 kg m^2", Quantity::Inertia), std::invalid_argument);
  EXPECT_THROW(ParseQuantity("10001 kg m^2", Quantity::Inertia), std::invalid_argument);
  EXPECT_THROW(ParseQuantity("1e8 Nm s/rad", Quantity::Damping), std::invalid_argument);
  try {
    ParseQuantity("1e308 Nm/rad", Quantity::Stiffness);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "'1e308 Nm/rad' is outside the accepted stiffness range (magnitude at most 1e+09 Nm/rad)");
  }
}

}  // namespace
}  // namespace ttfit::models
