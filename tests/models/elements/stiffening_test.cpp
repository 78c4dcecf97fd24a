// The stiffening law k(Omega) = k (1 + a (Omega / Omega_ref)^2) of arc springs pressed into
// their guides (`stiffening: {a, ref_speed}` on spring and staged_spring, docs/elements.md):
//   [J1] ==k(Omega)== [J2], driven on J1, Omega the operating speed (both turn freely).
// Checked against the closed form fn = sqrt(k (J1 + J2) / (J1 J2)) / 2 pi with the law's k at
// several speeds, on a constant and on a table; a structural damper across it follows the law;
// a staged spring stiffens every stage and its knee torque with the same factor (the knee
// angle stays); the law's values are parameters the writer round-trips; bad values are refused
// with one line naming the key.
#include "models/assembly.hpp"
#include "models/error.hpp"
#include "models/linear.hpp"
#include "models/model_loader.hpp"
#include "models/model_writer.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>

namespace ttfit::models {
namespace {

std::string TwoInertias(const std::string& spring) {
  return "model: stiffening\n"
         "nodes:\n"
         "  J1: {inertia: 0.02 kg m^2}\n"
         "  J2: {inertia: 0.05 kg m^2}\n"
         "elements:\n"
         "  arc: " + spring + "\n"
         "  loss: {type: structural_damper, across: arc, loss_factor: 0.1, reference: 50 Hz}\n"
         "excitation: {node: J1}\n"
         "operating: {speed_node: J1}\n"
         "sensors:\n"
         "  T_out: {torque_of: arc}\n";
}

const std::string kLaw = "{type: spring, between: [J1, J2], stiffness: 40 Nm/deg, stiffening: {a: 0.3, ref_speed: 2000 rpm}}";

double ClosedForm(double k, double j1, double j2) { return std::sqrt(k * (j1 + j2) / (j1 * j2)) / (2 * kPi); }

// The undamped natural frequency (Hz) of the model at `rpm` (the structural damper off).
double UndampedFrequency(const Model& m, double rpm) {
  std::vector<double> p = m.parameters.values();
  p[static_cast<size_t>(m.parameters.Index("loss.loss_factor"))] = 0;
  const Assembly a(*m.network, p, {rpm * kRpmToRadPerS, 0, 0});
  std::vector<double> f;
  for (const auto& mode : ComputeModes(ComputeStateSpace(a))) {
    if (mode.kind == "oscillatory") f.push_back(mode.fn_Hz);
  }
  EXPECT_EQ(f.size(), 1u) << rpm;
  return f.empty() ? NAN : f[0];
}

double Law(double k, double a, double rpm, double ref_rpm) { return k * (1 + a * (rpm / ref_rpm) * (rpm / ref_rpm)); }

TEST(Stiffening, SpringStiffensWithTheSquareOfTheMeanSpeed) {
  const Model m = LoadModelFromString(TwoInertias(kLaw), "law.yaml");
  const double k = 40 / kDegToRad;
  for (double rpm : {0.0, 750.0, 1500.0, 2000.0, 3000.0}) {
    const double fn = ClosedForm(Law(k, 0.3, rpm, 2000), 0.02, 0.05);
    EXPECT_NEAR(UndampedFrequency(m, rpm), fn, 1e-9 * fn) << rpm;
  }
}

TEST(Stiffening, OnATableTheFactorMultipliesTheInterpolatedValue) {
  const Model m = LoadModelFromString(
      TwoInertias("{type: spring, between: [J1, J2], stiffness: {table: {speed: [1000 rpm, 2000 rpm], stiffness: [40 Nm/deg, "
                  "60 Nm/deg]}}, stiffening: {a: 0.5, ref_speed: 1000 rpm}}"),
      "table.yaml");
  const double k1 = 40 / kDegToRad, k2 = 60 / kDegToRad;
  const struct {
    double rpm, k;
  } cases[] = {{500, k1}, {1500, 0.5 * (k1 + k2)}, {2500, k2}};
  for (const auto& c : cases) {
    const double fn = ClosedForm(Law(c.k, 0.5, c.rpm, 1000), 0.02, 0.05);
    EXPECT_NEAR(UndampedFrequency(m, c.rpm), fn, 1e-9 * fn) << c.rpm;
  }
}

TEST(Stiffening, StructuralDamperAcrossItFollowsTheLaw) {
  // at 1500 rpm the law's k is 40 (1 + 0.3 * 0.5625) Nm/deg: the TTFRF (its damping included,
  // c = eta k(Omega) / omega_ref) is that of a constant spring of that stiffness
  const Model m = LoadModelFromString(TwoInertias(kLaw), "law.yaml");
  const double k_deg = Law(40, 0.3, 1500, 2000);
  const Model ms = LoadModelFromString(
      TwoInertias("{type: spring, between: [J1, J2], stiffness: " + std::to_string(k_deg) + " Nm/deg}"), "scalar.yaml");
  const std::vector<double> f = {5, 20, 35, 50, 80};
  const Assembly a(*m.network, m.parameters.values(), {1500 * kRpmToRadPerS, 0, 0});
  const Assembly as(*ms.network, ms.parameters.values(), {1500 * kRpmToRadPerS, 0, 0});
  const Ttfrf t = ComputeTtfrf(a, f), ts = ComputeTtfrf(as, f);
  for (size_t i = 0; i < f.size(); ++i) {
    EXPECT_NEAR(t.magnitude[i], ts.magnitude[i], 1e-9 * ts.magnitude[i]) << f[i];
    EXPECT_NEAR(t.phase_deg[i], ts.phase_deg[i], 1e-6) << f[i];
  }
}

TEST(Stiffening, StagedSpringStiffensEveryStageAndKeepsItsKneeAngle) {
  // 17 | 40 Nm/deg, knee 6 deg, a = 0.25 at 2000 rpm: at 2000 rpm the stages are 21.25 and
  // 50 Nm/deg and the knee torque 127.5 Nm (102 Nm at rest); the dyno holds J3's speed
  const std::string text =
      "model: ss\n"
      "nodes:\n"
      "  J1: {inertia: 0.05 kg m^2}\n"
      "  J2: {inertia: 0.08 kg m^2}\n"
      "  J3: {inertia: 1 kg m^2}\n"
      "elements:\n"
      "  damper: {type: staged_spring, between: [J1, J2], stiffness: [17 Nm/deg, 40 Nm/deg], knees: [6 deg], "
      "stiffening: {a: 0.25, ref_speed: 2000 rpm}}\n"
      "  k2: {type: spring, between: [J2, J3], stiffness: 100000 Nm/rad}\n"
      "  dyno: {type: speed_source, node: J3}\n"
      "excitation: {node: J1}\n"
      "operating: {speed_node: J3}\n"
      "sensors:\n"
      "  T_out: {torque_of: k2}\n"
      "ttfrf: {output: T_out}\n";
  const Model model = LoadModelFromString(text, "ss.yaml");
  const double nm_per_deg = kDegToRad;  // N m/rad -> N m/deg
  for (double rpm : {0.0, 2000.0}) {
    const double f = 1 + 0.25 * (rpm / 2000) * (rpm / 2000);
    const double knee_torque = 17 * 6 * f;
    for (double Tm : {0.5 * knee_torque, 0.99 * knee_torque, 1.01 * knee_torque, 1.5 * knee_torque}) {
      OperatingPoint op;
      op.speed_rad_s = rpm * kRpmToRadPerS;
      op.mean_torque_Nm = Tm;
      const Assembly a(*model.network, model.parameters.values(), op);
      const double defl_deg = std::abs(a.q0()[0] - a.q0()[1]) / kDegToRad;
      const double expect_deg = Tm <= knee_torque ? Tm / (17 * f) : 6 + (Tm - knee_torque) / (40 * f);
      EXPECT_NEAR(defl_deg, expect_deg, 1e-8) << rpm << " rpm, " << Tm << " Nm";
      const Eigen::VectorXd zero = Eigen::VectorXd::Zero(a.nq());
      const auto tan = a.ComputeTangent(0, a.q0().data(), zero.data(), a.z0().data(), true);
      EXPECT_NEAR(tan.K(0, 0) * nm_per_deg, (Tm < knee_torque ? 17 : 40) * f, 1e-9) << rpm << " rpm, " << Tm << " Nm";
    }
  }
}

TEST(Stiffening, LawValuesAreParametersThatTheWriterRoundTrips) {
  const std::string text = TwoInertias(kLaw);
  const Model m = LoadModelFromString(text, "law.yaml");
  const int a = m.parameters.Index("arc.stiffening.a");
  const int ref = m.parameters.Index("arc.stiffening.ref_speed");
  EXPECT_EQ(m.parameters.info(ref).user_unit, "rpm");
  EXPECT_NEAR(m.parameters[ref], 2000 * kRpmToRadPerS, 1e-12);
  std::vector<double> v = m.parameters.values();
  v[static_cast<size_t>(a)] = 0.42;
  const std::string back_text = WriteParameterValues(text, "law.yaml", v);
  EXPECT_NE(back_text.find("stiffening: {a: 0.42, ref_speed: 2000 rpm}"), std::string::npos) << back_text;
  const Model back = LoadModelFromString(back_text, "back.yaml");
  EXPECT_DOUBLE_EQ(back.parameters.Get("arc.stiffening.a"), 0.42);
  EXPECT_NEAR(UndampedFrequency(back, 2000), ClosedForm(Law(40 / kDegToRad, 0.42, 2000, 2000), 0.02, 0.05), 1e-6);
}

std::string ErrorOf(const std::string& spring) {
  try {
    LoadModelFromString(TwoInertias(spring), "bad.yaml");
  } catch (const ModelError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(Stiffening, BadLawsAreRefusedWithOneLine) {
  EXPECT_EQ(ErrorOf("{type: spring, between: [J1, J2], stiffness: 40 Nm/deg, stiffening: {a: -0.1, ref_speed: 2000 rpm}}"),
            "bad.yaml:6: elements.arc.stiffening.a: must be >= 0 (got -0.1)");
  EXPECT_EQ(ErrorOf("{type: spring, between: [J1, J2], stiffness: 40 Nm/deg, stiffening: {a: 0.1, ref_speed: 0 rpm}}"),
            "bad.yaml:6: elements.arc.stiffening.ref_speed: must be > 0 (got 0 rpm)");
  EXPECT_EQ(ErrorOf("{type: spring, between: [J1, J2], stiffness: 40 Nm/deg, stiffening: {a: 0.1}}"),
            "bad.yaml:6: elements.arc.stiffening: missing required key 'ref_speed'");
  EXPECT_EQ(ErrorOf("{type: spring, between: [J1, J2], stiffness: 40 Nm/deg, stiffening: {a: 0.1, ref_speed: 2000 rpm, b: 1}}"),
            "bad.yaml:6: elements.arc.stiffening.b: unknown key 'b' (allowed: a, ref_speed)");
}

}  // namespace
}  // namespace ttfit::models
