// Multi-tone records in the linear TTFRF (ComputeTtfrf with records): the single-tone form as
// the special case, the friction interaction between the tones of a record, a CPA with friction
// (describing speed on the pendulum's own coordinate), and the errors a record can raise.
#include "models/assembly.hpp"
#include "models/error.hpp"
#include "models/linear.hpp"
#include "models/model_loader.hpp"
#include "models/units.hpp"

#include <gtest/gtest.h>
#include <fmt/core.h>

#include <cmath>
#include <vector>

namespace ttfit::models {
namespace {

//   T -> [J1] ==k1 + friction F== [J2] --k2, c2-- ground        output: torque in k2
std::string TwoDof(double F) {
  return fmt::format(
      "model: fr2\nnodes:\n  J1: {{inertia: 0.05 kg m^2}}\n  J2: {{inertia: 0.08 kg m^2}}\nelements:\n"
      "  k1: {{type: spring, between: [J1, J2], stiffness: 17 Nm/deg}}\n"
      "  fr: {{type: friction, between: [J1, J2], torque: {} Nm, slip_speed: 0.3 rad/s}}\n"
      "  k2: {{type: spring_damper, between: [J2, ground], stiffness: 3000 Nm/rad, damping: 0.5 Nm s/rad}}\n"
      "excitation: {{node: J1}}\nsensors:\n  T_out: {{torque_of: k2}}\nttfrf: {{output: T_out}}\n",
      F);
}

Ttfrf Eval(double F, const std::vector<double>& f, const std::vector<ToneRecord>& records, double T = 10) {
  const Model m = LoadModelFromString(TwoDof(F), "fr2.yaml");
  OperatingPoint op;
  op.amplitude_Nm = T;
  const Assembly a(*m.network, m.parameters.values(), op);
  return ComputeTtfrf(a, f, records);
}

TEST(MultiTone, OneTonePerRecordIsTheSingleToneForm) {
  const std::vector<double> f = LinearFrequencies(2, 40, 39);
  std::vector<ToneRecord> records;
  for (double x : f) records.push_back({{x}, {0.7}});
  const Ttfrf single = Eval(2.0, f, {});
  const Ttfrf one = Eval(2.0, f, records);
  for (size_t i = 0; i < f.size(); ++i) {
    EXPECT_NEAR(std::abs(one.value[i] - single.value[i]), 0.0, 1e-10 * std::abs(single.value[i])) << f[i];
  }
}

TEST(MultiTone, WithoutFrictionRecordsChangeNothing) {
  const std::vector<double> f = {5, 12, 31};
  const Ttfrf a = Eval(0.0, f, {});
  const Ttfrf b = Eval(0.0, f, {{{5, 12, 31}, {0.1, 2.0, 4.0}}});
  for (size_t i = 0; i < f.size(); ++i) EXPECT_NEAR(std::abs(a.value[i] - b.value[i]), 0.0, 1e-10 * std::abs(a.value[i]));
}

TEST(MultiTone, TheResonantToneMakesTheFrictionSlipForTheOthers) {
  // Resonance of J1-J2 on k1 near 16 Hz with the friction stuck; a tone there makes the
  // friction slip, so a 40 Hz tone in the same record sees less friction damping and more
  // transmission than when played alone.
  const Ttfrf alone = Eval(4.0, {40.0}, {});
  const Ttfrf together = Eval(4.0, {40.0}, {{{15.5, 40.0}, {0.0, 1.0}}});
  EXPECT_GT(std::abs(together.value[0] / alone.value[0] - 1.0), 0.02);
  // A weak partner far from resonance changes little.
  const Ttfrf weak = Eval(4.0, {40.0}, {{{40.0, 90.0}, {0.0, 1.0}}});
  EXPECT_LT(std::abs(weak.value[0] / alone.value[0] - 1.0), std::abs(together.value[0] / alone.value[0] - 1.0));
}

// A finite-difference column of a fit starts from its base point's state (MultiToneState):
// the values must be the cold evaluation's within the balances' tolerance, so the difference
// quotient is the cold one; a state that does not fit the records is not used at all.
TEST(MultiTone, AStartFromANearbyStateGivesTheColdValues) {
  const Model m = LoadModelFromString(TwoDof(4.0), "fr2.yaml");
  OperatingPoint op;
  op.amplitude_Nm = 10;
  const std::vector<double> f = {5, 15.5, 31, 40, 62};
  const std::vector<ToneRecord> records = {{{15.5, 40.0}, {0.0, 1.0}}, {{5.0, 31.0, 62.0}, {0.3, 2.0, 4.1}}};
  std::vector<double> p0 = m.parameters.values(), p1 = p0;
  const int k = m.parameters.Index("k1.stiffness");
  const double h = 1e-6 * p0[static_cast<size_t>(k)];
  p1[static_cast<size_t>(k)] += h;
  const Assembly a0(*m.network, p0, op), a1(*m.network, p1, op);
  MultiToneState s0;
  const Ttfrf base = ComputeTtfrf(a0, f, records, nullptr, &s0);
  ASSERT_EQ(s0.records.size(), 2u);
  // the resonant record keeps harmonic and intermodulation lines: the harmonic balance is started too
  ASSERT_GT(s0.records[0].harmonics.size(), 2u);
  const Ttfrf cold = ComputeTtfrf(a1, f, records);
  // as a fit's column runs it (no state asked for: the harmonic balance straight from the
  // stored lines), and with its state asked for (the tones' fixed point solved too)
  MultiToneState s1;
  const Ttfrf column = ComputeTtfrf(a1, f, records, &s0, nullptr), warm = ComputeTtfrf(a1, f, records, &s0, &s1);
  for (size_t i = 0; i < f.size(); ++i) {
    for (const Ttfrf* w : {&column, &warm}) {
      EXPECT_NEAR(std::abs(w->value[i] - cold.value[i]), 0.0, 1e-9 * std::abs(cold.value[i])) << f[i];
      const std::complex<double> dq_cold = (cold.value[i] - base.value[i]) / h, dq_warm = (w->value[i] - base.value[i]) / h;
      EXPECT_NEAR(std::abs(dq_warm - dq_cold), 0.0, 1e-3 * std::abs(dq_cold)) << f[i];
    }
  }
  // the state it returns is the cold solve's (the tones' fixed point within its tolerance)
  MultiToneState s1_cold;
  (void)ComputeTtfrf(a1, f, records, nullptr, &s1_cold);
  for (size_t r = 0; r < records.size(); ++r) {
    const auto& w = s1.records[r].z_df;
    const auto& c = s1_cold.records[r].z_df;
    ASSERT_EQ(w.size(), c.size());
    EXPECT_LT((w - c).cwiseAbs().maxCoeff(), 1e-8 * c.cwiseAbs().maxCoeff()) << r;
  }
  // a state of other records is not used: the values are the cold ones exactly, whether the
  // tones differ or only the grid (harmonic numbers 1 and 2 of 10 Hz against those of 5 Hz)
  const std::vector<ToneRecord> other = {{{15.5, 40.0}, {0.0, 1.0}}, {{5.0, 31.0}, {0.3, 2.0}}};
  const std::vector<double> g = {5, 31};
  MultiToneState s_other;
  (void)ComputeTtfrf(a0, g, other, nullptr, &s_other);
  const std::vector<ToneRecord> swapped = {other[1], other[0]};
  const Ttfrf cold_g = ComputeTtfrf(a1, g, swapped), warm_g = ComputeTtfrf(a1, g, swapped, &s_other, nullptr);
  for (size_t i = 0; i < g.size(); ++i) EXPECT_EQ(warm_g.value[i], cold_g.value[i]) << g[i];
  MultiToneState s_5;
  (void)ComputeTtfrf(a0, std::vector<double>{5, 10}, std::vector<ToneRecord>{{{5.0, 10.0}, {0.0, 1.0}}}, nullptr, &s_5);
  const std::vector<double> g10 = {10, 20};
  const std::vector<ToneRecord> r10 = {{{10.0, 20.0}, {0.0, 1.0}}};
  const Ttfrf cold_10 = ComputeTtfrf(a1, g10, r10), warm_10 = ComputeTtfrf(a1, g10, r10, &s_5, nullptr);
  for (size_t i = 0; i < g10.size(); ++i) EXPECT_EQ(warm_10.value[i], cold_10.value[i]) << g10[i];
}

TEST(MultiTone, RecordsThatCannotBeSolvedAreRefusedByName) {
  // Not on a common grid within 1e5 lines.
  EXPECT_THROW(Eval(2.0, {10.0}, {{{10.0, 10.0 * std::sqrt(2.0)}, {0.0, 0.0}}}), ModelError);
  // A tone in two records; tones and phases of different count.
  EXPECT_THROW(Eval(2.0, {10.0}, {{{10.0, 20.0}, {0.0, 0.0}}, {{10.0, 30.0}, {0.0, 0.0}}}), ModelError);
  EXPECT_THROW(Eval(2.0, {10.0}, {{{10.0, 20.0}, {0.0}}}), ModelError);
  // A tone twice in one record; a tone or phase that is not finite, a tone <= 0.
  EXPECT_THROW(Eval(2.0, {10.0}, {{{10.0, 20.0, 20.0}, {0.0, 0.0, 1.0}}}), ModelError);
  EXPECT_THROW(Eval(2.0, {10.0}, {{{10.0, std::nan("")}, {0.0, 0.0}}}), ModelError);
  EXPECT_THROW(Eval(2.0, {10.0}, {{{10.0, 20.0}, {0.0, std::nan("")}}}), ModelError);
  EXPECT_THROW(Eval(2.0, {10.0}, {{{10.0, -20.0}, {0.0, 0.0}}}), ModelError);
  try {
    Eval(2.0, {10.0}, {{{10.0, 10.0 * std::sqrt(2.0)}, {0.0, 0.0}}});
  } catch (const ModelError& e) {
    EXPECT_NE(std::string(e.what()).find("common frequency grid"), std::string::npos) << e.what();
  }
}

TEST(MultiTone, PendulumFrictionIsLinearisedOnThePendulumSpeed) {
  // A host with a CPA whose pivot has friction: the describing speed is psi'. One tone per
  // record equals the single-tone form; two tones interact (finite, different values).
  const std::string y =
      "model: cpa_rotor\nnodes:\n  J_in: {inertia: 0.05 kg m^2}\n  J_h: {inertia: 0.04 kg m^2}\n"
      "  J_out: {inertia: 0.06 kg m^2}\nelements:\n"
      "  k1: {type: spring, between: [J_in, J_h], stiffness: 20000 Nm/rad}\n"
      "  k2: {type: spring, between: [J_h, J_out], stiffness: 15000 Nm/rad}\n"
      "  cpa: {type: cpa, host: J_h, mass: 1.2 kg, pivot_radius: 80 mm, arm: 20 mm, damping: 0.0003 Nm s/rad, count: 4, "
      "friction: 0.05 Nm, slip_speed: 0.05 rad/s}\n"
      "excitation: {node: J_in}\nsensors:\n  T_in: {torque_of: k1}\n  T_out: {torque_of: k2}\n"
      "ttfrf: {output: T_out, input: T_in}\noperating: {speed_node: J_h}\n";
  const Model m = LoadModelFromString(y, "cpa.yaml");
  OperatingPoint op;
  op.speed_rad_s = 1500 * kRpmToRadPerS;
  op.amplitude_Nm = 50;
  const Assembly a(*m.network, m.parameters.values(), op);
  const std::vector<double> f = {30.0, 50.0};
  const Ttfrf single = ComputeTtfrf(a, f);
  const Ttfrf one = ComputeTtfrf(a, f, std::vector<ToneRecord>{{{30.0}, {0.0}}, {{50.0}, {0.0}}});
  const Ttfrf two = ComputeTtfrf(a, f, std::vector<ToneRecord>{{{30.0, 50.0}, {0.0, 0.5}}});
  for (size_t i = 0; i < f.size(); ++i) {
    EXPECT_NEAR(std::abs(one.value[i] - single.value[i]), 0.0, 1e-10 * std::abs(single.value[i]));
    EXPECT_TRUE(std::isfinite(two.magnitude[i]));
    EXPECT_GT(std::abs(two.value[i] / single.value[i] - 1.0), 1e-4) << f[i];
  }
}

}  // namespace
}  // namespace ttfit::models
