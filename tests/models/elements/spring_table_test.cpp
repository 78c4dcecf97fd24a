// A spring whose stiffness is a table over mean speed (arc springs that stiffen with speed):
//   [J1] ==k(Omega)== [J2], driven on J1, Omega the operating speed (both turn freely).
// Checked against the closed form fn = sqrt(k (J1 + J2) / (J1 J2)) / 2 pi at the knots, between them (linear
// interpolation) and beyond them (clamped); a structural damper across it follows k(Omega);
// and the knots are parameters with paths, units and table speeds like friction.torque's.
#include "models/assembly.hpp"
#include "models/linear.hpp"
#include "models/model_loader.hpp"
#include "models/model_writer.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

namespace ttfit::models {
namespace {

const char* kModel = R"(model: spring_table
nodes:
  J1: {inertia: 0.02 kg m^2}
  J2: {inertia: 0.05 kg m^2}
elements:
  arc:    {type: spring, between: [J1, J2], stiffness: {table: {speed: [1000 rpm, 2000 rpm], stiffness: [40 Nm/deg, 60 Nm/deg]}}}
  loss:   {type: structural_damper, across: arc, loss_factor: 0.1, reference: 50 Hz}
excitation: {node: J1}
operating: {speed_node: J1}
sensors:
  T_out: {torque_of: arc}
)";

// Undamped natural frequency (Hz) of J1 -k- J2, free-free.
double ClosedForm(double k, double j1, double j2) { return std::sqrt(k * (j1 + j2) / (j1 * j2)) / (2 * kPi); }

std::vector<double> UndampedFrequencies(const Model& m, double rpm) {
  std::vector<double> p = m.parameters.values();
  p[static_cast<size_t>(m.parameters.Index("loss.loss_factor"))] = 0;
  const Assembly a(*m.network, p, {rpm * kRpmToRadPerS, 0, 0});
  std::vector<double> f;
  for (const auto& mode : ComputeModes(ComputeStateSpace(a))) {
    if (mode.kind == "oscillatory") f.push_back(mode.fn_Hz);
  }
  std::sort(f.begin(), f.end());
  return f;
}

TEST(SpringTable, StiffnessFollowsTheMeanSpeedInterpolatedAndClamped) {
  const Model m = LoadModelFromString(kModel, "spring_table.yaml");
  const double k1 = 40 / kDegToRad, k2 = 60 / kDegToRad;
  const struct {
    double rpm, k;
  } cases[] = {{500, k1}, {1000, k1}, {1250, 0.75 * k1 + 0.25 * k2}, {1500, 0.5 * (k1 + k2)}, {2000, k2}, {3000, k2}};
  for (const auto& c : cases) {
    const auto f = UndampedFrequencies(m, c.rpm);
    const double fn = ClosedForm(c.k, 0.02, 0.05);
    ASSERT_EQ(f.size(), 1u) << c.rpm;
    EXPECT_NEAR(f[0], fn, 1e-9 * fn) << c.rpm;
  }
}

TEST(SpringTable, StructuralDamperAcrossItFollowsTheTable) {
  const Model m = LoadModelFromString(kModel, "spring_table.yaml");
  // c = eta k(Omega) / omega_ref: the loss element's damping at 1500 rpm is that of the
  // interpolated stiffness; compare the TTFRF's damping with a scalar spring of that stiffness
  const double k = 0.5 * (40 + 60);
  std::string scalar = kModel;
  const auto at = scalar.find("{table:");
  scalar.replace(at, scalar.find("}}}", at) + 2 - at, std::to_string(k) + " Nm/deg");
  const Model ms = LoadModelFromString(scalar, "scalar.yaml");
  const std::vector<double> f = {5, 20, 35, 50, 80};
  const Assembly a(*m.network, m.parameters.values(), {1500 * kRpmToRadPerS, 0, 0});
  const Assembly as(*ms.network, ms.parameters.values(), {1500 * kRpmToRadPerS, 0, 0});
  const Ttfrf t = ComputeTtfrf(a, f), ts = ComputeTtfrf(as, f);
  for (size_t i = 0; i < f.size(); ++i) {
    EXPECT_NEAR(t.magnitude[i], ts.magnitude[i], 1e-9 * ts.magnitude[i]) << f[i];
    EXPECT_NEAR(t.phase_deg[i], ts.phase_deg[i], 1e-7) << f[i];
  }
}

TEST(SpringTable, KnotsAreParametersThatTheWriterRoundTrips) {
  const Model m = LoadModelFromString(kModel, "spring_table.yaml");
  const auto knots = m.parameters.TableKnots("arc.stiffness");
  ASSERT_EQ(knots.size(), 2u);
  EXPECT_EQ(m.parameters.info(knots[0]).path, "arc.stiffness[0]");
  EXPECT_EQ(m.parameters.info(knots[1]).user_unit, "Nm/deg");
  EXPECT_NEAR(*m.parameters.info(knots[1]).table_x, 2000 * kRpmToRadPerS, 1e-12);
  std::vector<double> v = m.parameters.values();
  v[static_cast<size_t>(knots[1])] = 70 / kDegToRad;  // 70 Nm/deg
  const std::string text = WriteParameterValues(kModel, "spring_table.yaml", v);
  EXPECT_NE(text.find("stiffness: [40 Nm/deg, 70 Nm/deg]"), std::string::npos) << text;
  const Model back = LoadModelFromString(text, "back.yaml");
  EXPECT_NEAR(back.parameters.Get("arc.stiffness[1]"), 70 / kDegToRad, 1e-9);
}

}  // namespace
}  // namespace ttfit::models
