// Calibration: recovery on synthetic data inside the model class, the chapter-2 equivalent TVA
// of the pTVAs (eq. 2.9), bad-input rules with pinned messages, non-convergence, outputs.
#include "estimation/calibration/calibration.hpp"
#include "tests/estimation/calibration/synthetic_helpers.hpp"
#include "estimation/signal/test_plan.hpp"
#include "models/assembly.hpp"
#include "models/linear.hpp"
#include "models/model_loader.hpp"
#include "models/units.hpp"

#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace ttfit::calibration {
namespace {

using ::testing::HasSubstr;

std::string ModelPath(const std::string& name) { return std::string(TTFIT_SOURCE_DIR) + "/configs/models/" + name + ".yaml"; }

// Linear TTFRF of a model (its own parameter values) at the given speeds: a perfect measurement.
data::Dataset Synthesize(const models::Model& m, const std::vector<double>& speeds_rpm, double f0, double f1, double df) {
  return testing::PerfectDataset(m, speeds_rpm, testing::Tones(f0, f1, df));
}

ParameterConfig Param(std::string path, std::string initial, std::string lower, std::string upper,
                      Scale scale = Scale::Linear) {
  ParameterConfig p;
  p.path = std::move(path);
  p.initial = std::move(initial);
  p.lower = std::move(lower);
  p.upper = std::move(upper);
  p.scale = scale;
  p.where = "calib.yaml: parameters[" + p.path + "]";
  return p;
}

CalibConfig Base(const std::string& model) {
  CalibConfig c;
  c.source = "calib.yaml";
  c.model_path = ModelPath(model);
  c.dataset_path = "synthetic.h5";
  c.solver.progress = false;
  return c;
}

// Five seeded random (Latin-hypercube) starts; all must land on the truth.
void ExpectRecovery(const Problem& p, const FitResult& r, const std::vector<double>& truth,
                    const std::vector<double>& tol_rel) {
  ASSERT_EQ(r.starts.size(), 5u);
  for (const auto& s : r.starts) {
    EXPECT_TRUE(s.converged) << s.message;
    for (size_t j = 0; j < truth.size(); ++j) {
      EXPECT_NEAR(s.value_si[j] / truth[j], 1.0, tol_rel[j]) << p.parameters()[j].name << " from start " << s.start_si[j];
      EXPECT_NEAR(s.value_si[j] / r.value_si[j], 1.0, 1e-4) << "starts disagree on " << p.parameters()[j].name;
    }
  }
}

TEST(CalibrationRecovery, Dyno2DofShaftStiffnessAndDampingFromFiveStarts) {
  const models::Model truth = models::LoadModel(ModelPath("dyno_2dof"));
  const data::Dataset ds = Synthesize(truth, {0}, 5, 60, 0.1);
  CalibConfig c = Base("dyno_2dof");
  c.parameters = {Param("shaft.stiffness", "1100 Nm/rad", "900 Nm/rad", "1700 Nm/rad"),
                  Param("shaft.damping", "0.5 Nm s/rad", "0.05 Nm s/rad", "1 Nm s/rad", Scale::Log)};
  c.solver.multistart = 5;
  c.solver.include_initial = false;
  c.solver.seed = 11;
  const Problem p(c, models::LoadModel(c.model_path), ds);
  const FitResult r = RunFit(p);
  EXPECT_TRUE(r.converged) << r.termination;
  ExpectRecovery(p, r, {1295.7, 0.18}, {0.01, 0.05});
  EXPECT_LT(r.rms_error_db, 1e-3);
  std::printf("dyno_2dof: K = %.4f Nm/rad (truth 1295.7), C = %.5f Nm s/rad (truth 0.18), %ld evaluations, %.3f s\n",
              r.value_si[0], r.value_si[1], r.evaluations, r.wall_s);
}

TEST(CalibrationRecovery, TraditionalTvaFourParametersFromFiveStarts) {
  const models::Model truth = models::LoadModel(ModelPath("tva_traditional"));
  const data::Dataset ds = Synthesize(truth, {0}, 2, 60, 0.2);
  CalibConfig c = Base("tva_traditional");
  c.parameters = {Param("J3.inertia", "", "0.06 kg m^2", "0.1 kg m^2"),
                  Param("tva.stiffness", "", "350 Nm/rad", "550 Nm/rad"),
                  Param("tva.damping", "", "0.5 Nm s/rad", "5 Nm s/rad", Scale::Log),
                  Param("shaft.damping", "", "0.1 Nm s/rad", "2 Nm s/rad", Scale::Log)};
  c.solver.multistart = 5;
  c.solver.include_initial = false;
  c.solver.seed = 3;
  const Problem p(c, models::LoadModel(c.model_path), ds);
  const FitResult r = RunFit(p);
  EXPECT_TRUE(r.converged) << r.termination;
  ExpectRecovery(p, r, {0.0802, 456, 2, 0.48}, {0.01, 0.01, 0.05, 0.05});
}

// Fitting a traditional TVA (appendix A.1) to a pTVA's TTFRF: the absorber comes out as the
// pTVA's own reflected through 1/G^2 (eq. 2.9), and J1 absorbs J3/G^2.
struct Equivalent {
  double J1, Jt, Kt, Ct, Cs;
};
Equivalent FitEquivalentTva(const std::string& ptva) {
  const models::Model truth = models::LoadModel(ModelPath(ptva));
  const data::Dataset ds = Synthesize(truth, {0}, 2, 60, 0.2);
  CalibConfig c = Base("tva_traditional");
  c.parameters = {Param("J1.inertia", "0.1 kg m^2", "0.05 kg m^2", "0.2 kg m^2"),
                  Param("J3.inertia", "0.05 kg m^2", "0.005 kg m^2", "0.2 kg m^2", Scale::Log),
                  Param("tva.stiffness", "300 Nm/rad", "50 Nm/rad", "1000 Nm/rad", Scale::Log),
                  Param("tva.damping", "1 Nm s/rad", "0.05 Nm s/rad", "10 Nm s/rad", Scale::Log),
                  Param("shaft.damping", "1 Nm s/rad", "0.05 Nm s/rad", "5 Nm s/rad", Scale::Log)};
  c.objective.phase_deg = 0.01;
  c.solver.global = GlobalAlgorithm::None;
  const Problem p(c, models::LoadModel(c.model_path), ds);
  const FitResult r = RunFit(p);
  EXPECT_TRUE(r.converged) << r.termination;
  EXPECT_LT(r.rms_error_db, 0.01);
  return {r.value_si[0], r.value_si[1], r.value_si[2], r.value_si[3], r.value_si[4]};
}

TEST(CalibrationChapter2, EquivalentTvaOfSunPtva) {
  const double G = 39.0 / 120.0, G2 = G * G;
  const Equivalent e = FitEquivalentTva("ptva_sun");
  std::printf("sun pTVA  -> TVA: J1 %.5f (0.07 + J3/G^2 = %.5f), Jtva %.5f (J4/G^2 = %.5f, Table 2.3: 0.0802), "
              "Ktva %.2f (K34/G^2 = %.2f, Table 2.3: 456), Ctva %.3f (C34/G^2 = %.3f, Table 2.3: 2), shaft C %.3f (0.480)\n",
              e.J1, 0.07 + 0.002073 / G2, e.Jt, 0.008476 / G2, e.Kt, 47.39 / G2, e.Ct, 0.2 / G2, e.Cs);
  EXPECT_NEAR(e.J1 / (0.07 + 0.002073 / G2), 1, 0.01);
  EXPECT_NEAR(e.Jt / (0.008476 / G2), 1, 0.01);
  EXPECT_NEAR(e.Kt / (47.39 / G2), 1, 0.01);
  EXPECT_NEAR(e.Ct / (0.2 / G2), 1, 0.05);
  EXPECT_NEAR(e.Cs / 0.48, 1, 0.05);
}

TEST(CalibrationChapter2, EquivalentTvaOfRingPtva) {
  const double G = 81.0 / 120.0, G2 = G * G;
  const Equivalent e = FitEquivalentTva("ptva_ring");
  std::printf("ring pTVA -> TVA: J1 %.5f (0.07 + J3/G^2 = %.5f), Jtva %.5f (J4/G^2 = %.5f, Table 2.3: 0.0186), "
              "Ktva %.2f (K34/G^2 = %.2f, Table 2.3: 238), Ctva %.3f (C34/G^2 = %.3f, Table 2.3: 0.7), shaft C %.3f (1.58)\n",
              e.J1, 0.07 + 0.004735 / G2, e.Jt, 0.008476 / G2, e.Kt, 99 / G2, e.Ct, 0.3 / G2, e.Cs);
  EXPECT_NEAR(e.J1 / (0.07 + 0.004735 / G2), 1, 0.01);
  EXPECT_NEAR(e.Jt / (0.008476 / G2), 1, 0.01);
  EXPECT_NEAR(e.Kt / (99 / G2), 1, 0.01);
  EXPECT_NEAR(e.Ct / (0.3 / G2), 1, 0.05);
}

// ---------------------------------------------------------------- bad input, before solving
class CalibrationBadInput : public ::testing::Test {
 protected:
  void SetUp() override {
    model_ = models::LoadModel(ModelPath("dyno_2dof"));
    ds_ = Synthesize(model_, {0}, 5, 60, 0.5);
    cfg_ = Base("dyno_2dof");
    cfg_.parameters = {Param("shaft.stiffness", "1200 Nm/rad", "900 Nm/rad", "1700 Nm/rad")};
  }
  std::string Error() {
    try {
      Problem p(cfg_, model_, ds_);
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return "no error";
  }
  models::Model model_;
  data::Dataset ds_;
  CalibConfig cfg_;
};

TEST_F(CalibrationBadInput, UnknownParameterPathListsTheModelsPaths) {
  cfg_.parameters[0] = Param("shaft.stiff", "1200 Nm/rad", "900 Nm/rad", "1700 Nm/rad");
  EXPECT_EQ(Error(),
            "calib.yaml: parameters[shaft.stiff]: path: unknown parameter 'shaft.stiff' (the model has: J1.inertia, "
            "J2.inertia, shaft.stiffness, shaft.damping)");
}

TEST_F(CalibrationBadInput, InitialOutsideBounds) {
  cfg_.parameters[0].initial = "2000 Nm/rad";
  EXPECT_EQ(Error(), "calib.yaml: parameters[shaft.stiffness]: initial: initial value 2000 Nm/rad of 'shaft.stiffness' is "
                     "outside the bounds [900 Nm/rad, 1700 Nm/rad]");
}

TEST_F(CalibrationBadInput, InvertedBounds) {
  cfg_.parameters[0].lower = "1800 Nm/rad";
  EXPECT_EQ(Error(), "calib.yaml: parameters[shaft.stiffness]: lower: bounds of 'shaft.stiffness' are inverted or empty "
                     "(lower 1800 Nm/rad >= upper 1700 Nm/rad)");
}

TEST_F(CalibrationBadInput, EmptyBand) {
  cfg_.bands = {{70, 80}};
  EXPECT_EQ(Error(), "calib.yaml: bands: point '0rpm' has no tones in [70, 80] Hz (its tones span 5..60 Hz)");
}

TEST_F(CalibrationBadInput, AllCoherenceZero) {
  for (auto& c : ds_.points[0].coherence) c = 0;
  EXPECT_EQ(Error(), "calib.yaml: point '0rpm': coherence is zero at every tone in the band(s), nothing to fit");
}

TEST_F(CalibrationBadInput, TimeModeNeedsThePlan) {
  cfg_.mode = EvalMode::Time;
  EXPECT_EQ(Error(), "calib.yaml: mode: mode 'time' needs 'plan:' (the dataset's own test plan, relative to the CALIB file)");
}

TEST_F(CalibrationBadInput, TimeModeDataPointWithoutAPlanPoint) {
  cfg_.mode = EvalMode::Time;
  const signal::TestPlan plan = signal::ParseTestPlan(R"(name: p
sampling: {fs: 256 Hz, settle: 1 s, record: 2 s}
spectral: {df: 0.5 Hz, overlap: 0.5, window: hann}
frequencies: [10 Hz, 20 Hz]
excitation: {tones_per_record: 2, phases: zero}
points: [{speed: 500 rpm, mean_torque: 0 Nm, amplitude: 10 Nm, label: a}]
)",
                                                      "p.yaml");
  try {
    Problem p(cfg_, model_, ds_, plan);
    FAIL() << "accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()),
              "calib.yaml: plan: dataset point '0rpm' (0 rpm, mean 0 Nm, amplitude 10 Nm) matches no point of p.yaml by "
              "label or by speed/mean torque/amplitude (plan points: a (500 rpm, 0 Nm, 10 Nm))");
  }
}

// Time mode with explicit records that differ per point (a `records:` test matrix): each data
// point is simulated with the records of its own plan point, not with those of point 0.
TEST(TimeEvaluator, UsesThePerPointRecordsOfItsPlanPoint) {
  const models::Model model = models::LoadModel(ModelPath("dyno_2dof"));
  signal::TestPlan plan = signal::ParseTestPlan(R"(name: m
sampling: {fs: 512 Hz, settle: 1 s, record: 4 s}
spectral: {df: 0.5 Hz, overlap: 0.5, window: hann}
records: [{tones: [4 Hz, 17 Hz]}]
points:
  - {speed: 0 rpm, mean_torque: 0 Nm, amplitude: 5 Nm, label: a}
  - {speed: 0 rpm, mean_torque: 0 Nm, amplitude: 3 Nm, label: b}
)",
                                                "m.yaml");
  signal::PlanRecord b;
  b.index = 1;
  b.tones_Hz = {6, 23};
  b.phases_deg = {0, 90};
  plan.point_records = {plan.records, {b}};
  PointData pd;
  pd.id = "b";
  pd.plan_point = 1;
  pd.op.amplitude_Nm = 3;
  pd.frequency_Hz = {6, 23};
  const auto evaluator = MakeTimeEvaluator(plan, {pd}, true, "calib.yaml: plan");
  const models::Ttfrf t = evaluator->Evaluate(model, model.parameters.values(), pd);
  const models::Assembly a(*model.network, model.parameters.values(), pd.op);
  const models::Ttfrf ref = models::ComputeTtfrf(a, pd.frequency_Hz);
  ASSERT_EQ(t.magnitude.size(), 2u);
  for (size_t i = 0; i < 2; ++i) EXPECT_NEAR(t.magnitude[i] / ref.magnitude[i], 1, 0.01) << pd.frequency_Hz[i];
  // the tones of point a are not played at point b
  pd.frequency_Hz = {4, 17};
  EXPECT_THROW(MakeTimeEvaluator(plan, {pd}, true, "calib.yaml: plan"), std::invalid_argument);
}

TEST_F(CalibrationBadInput, TableKnotWithoutDataNearIt) {
  const std::string yaml = R"(model: fric
nodes: {J1: {inertia: 0.07 kg m^2}, J2: {inertia: 1.37 kg m^2}}
elements:
  shaft: {type: spring_damper, between: [J1, J2], stiffness: 1295.7 Nm/rad, damping: 0.18 Nm s/rad}
  fric: {type: friction, between: [J1, J2], slip_speed: 0.3 rad/s, torque: {table: {speed: [0 rpm, 1000 rpm, 2000 rpm, 3000 rpm], torque: [2 Nm, 2 Nm, 3 Nm, 7 Nm]}}}
excitation: {node: J1}
sensors: {T_shaft: {torque_of: shaft}}
ttfrf: {output: T_shaft}
)";
  model_ = models::LoadModelFromString(yaml, "fric.yaml");
  for (double s : {500.0, 900.0, 3500.0}) {
    data::MeasuredPoint p = ds_.points[0];
    p.id = fmt::format("{:g}rpm", s);
    p.output_speed_rpm = s;
    ds_.points.push_back(p);
  }
  ds_.points.erase(ds_.points.begin());
  cfg_.parameters.clear();
  TableConfig t;
  t.prefix = "fric.torque";
  t.where = "calib.yaml: tables[0]";
  cfg_.tables = {t};
  EXPECT_EQ(Error(), "calib.yaml: tables[0]: tables: knot 'fric.torque[2]' at 2000 rpm has no operating point between its "
                     "neighbours (1000..3000 rpm); remove the knot, hold it with fixed_knots, or add data");
  // holding the knot (and the 3000 rpm one, which only 3500 rpm would reach) leaves a valid problem
  t.fixed_knots = {"2000 rpm"};
  cfg_.tables = {t};
  EXPECT_EQ(Error(), "no error");
  t.fixed_knots = {"2500 rpm"};
  cfg_.tables = {t};
  EXPECT_EQ(Error(), "calib.yaml: tables[0]: fixed_knots: '2500 rpm' is not a knot of 'fric.torque' (knots: 0 rpm, "
                     "1000 rpm, 2000 rpm, 3000 rpm)");
  t.prefix = "fric.torq";
  cfg_.tables = {t};
  EXPECT_EQ(Error(), "calib.yaml: tables[0]: path: 'fric.torq' is not a table of the model (tables: fric.torque)");
}

// tables[].at_most: a knot above the other table's knot at the same speed is penalised (only
// there: knots at other speeds are not paired), one residual per common knot; the key names
// another fitted table of the same quantity.
TEST_F(CalibrationBadInput, KnotOrderingBetweenTables) {
  const std::string yaml = R"(model: two_fric
nodes: {J1: {inertia: 0.07 kg m^2}, J2: {inertia: 1.37 kg m^2}}
elements:
  shaft: {type: spring_damper, between: [J1, J2], stiffness: 1295.7 Nm/rad, damping: 0.18 Nm s/rad}
  fa: {type: friction, between: [J1, J2], slip_speed: 0.3 rad/s, torque: {table: {speed: [500 rpm, 1000 rpm, 1500 rpm], torque: [2 Nm, 3 Nm, 4 Nm]}}}
  fb: {type: friction, between: [J1, J2], slip_speed: 0.3 rad/s, torque: {table: {speed: [500 rpm, 1000 rpm, 2000 rpm], torque: [1 Nm, 1 Nm, 1 Nm]}}}
excitation: {node: J1}
sensors: {T_shaft: {torque_of: shaft}}
ttfrf: {output: T_shaft}
)";
  model_ = models::LoadModelFromString(yaml, "two_fric.yaml");
  ds_ = Synthesize(model_, {500, 1000, 1500, 2000}, 14, 32, 1.0);
  cfg_.parameters.clear();
  TableConfig a, b;
  a.prefix = "fa.torque";
  a.upper = "10 Nm";
  a.where = "calib.yaml: tables[0]";
  b.prefix = "fb.torque";
  b.upper = "10 Nm";
  b.where = "calib.yaml: tables[1]";
  b.at_most = "fa.torque";
  cfg_.tables = {a, b};
  const Problem p(cfg_, model_, ds_);
  cfg_.tables[1].at_most = "";
  const Problem unordered(cfg_, model_, ds_);
  ASSERT_EQ(p.num_residuals(), unordered.num_residuals() + 2);  // 500 and 1000 rpm are common
  // knots: fa[0..2] = params 0..2, fb[0..2] = params 3..5; fb[1] 1.5 Nm above fa[1]
  std::vector<double> u = p.InitialScaled();
  u[4] = p.ToScaled(4, 4.5);
  std::vector<double> r(static_cast<size_t>(p.num_residuals()));
  ASSERT_TRUE(p.Residuals(u.data(), r.data()));
  const double scale = 4;  // the larger table's largest knot
  EXPECT_EQ(r[r.size() - 2], 0.0);                       // 500 rpm: fb 1 <= fa 2
  EXPECT_NEAR(r[r.size() - 1], 30 * 1.5 / scale, 1e-12);  // 1000 rpm: fb 4.5 > fa 3
  std::vector<double> ru(static_cast<size_t>(unordered.num_residuals()));
  ASSERT_TRUE(unordered.Residuals(u.data(), ru.data()));
  for (size_t i = 0; i < ru.size(); ++i) EXPECT_EQ(r[i], ru[i]) << i;  // data residuals unchanged
  cfg_.tables[1].at_most = "fc.torque";
  EXPECT_EQ(Error(), "calib.yaml: tables[1]: at_most: 'fc.torque' is not another table under 'tables:'");
  cfg_.tables[1].at_most = "fb.torque";
  EXPECT_EQ(Error(), "calib.yaml: tables[1]: at_most: 'fb.torque' is not another table under 'tables:'");
  cfg_.tables[1].at_most = "fa.torque";
  cfg_.tables[1].fixed_knots = {"500 rpm", "1000 rpm"};
  EXPECT_EQ(Error(), "calib.yaml: tables[1]: at_most: 'fb.torque' and 'fa.torque' have no fitted knot at a common speed");
}

TEST(CalibrationConfig, ParsesEveryKeyAndRejectsTruthFiles) {
  const std::string yaml = R"(model: ../models/dyno_2dof.yaml
dataset: dyno.h5
points: all
bands: [[5, 40], [45, 60]]
parameters:
  - {path: shaft.stiffness, initial: 1200 Nm/rad, lower: 900 Nm/rad, upper: 1700 Nm/rad, scale: log, prior: "1300 ± 50 Nm/rad"}
  - {path: shaft.damping, initial: 0.2 Nm s/rad, lower: 0.01 Nm s/rad, upper: 1 Nm s/rad, prior: {mean: 0.2 Nm s/rad, sigma: 0.1 Nm s/rad}}
tables:
  - {path: fb.torque, lower: 0 Nm, upper: 9 Nm, scale: log, smoothness: 0.1, monotone: true, at_most: fa.torque, fixed_knots: [0 rpm]}
objective: {magnitude_db: 1, phase_deg: 0.1, fn: 10, zeta: 1}
mode: linear
solver: {method: lm, global: crs2, multistart: 4, seed: 42}
targets: {fn_pct: 5, zeta_pct: 15}
)";
  const CalibConfig c = ParseCalibConfig(yaml, "c.yaml", "/x/calib");
  EXPECT_EQ(c.model_path, "/x/models/dyno_2dof.yaml");
  EXPECT_EQ(c.dataset_path, "/x/calib/dyno.h5");
  ASSERT_EQ(c.bands.size(), 2u);
  EXPECT_EQ(c.bands[1].lo_Hz, 45);
  ASSERT_EQ(c.parameters.size(), 2u);
  EXPECT_EQ(c.parameters[0].scale, Scale::Log);
  EXPECT_EQ(*c.parameters[0].prior_mean, "1300 Nm/rad");
  EXPECT_EQ(*c.parameters[0].prior_sigma, "50 Nm/rad");
  ASSERT_EQ(c.tables.size(), 1u);
  EXPECT_EQ(c.tables[0].prefix, "fb.torque");
  EXPECT_EQ(*c.tables[0].upper, "9 Nm");
  EXPECT_EQ(c.tables[0].scale, Scale::Log);
  EXPECT_EQ(c.tables[0].smoothness, 0.1);
  EXPECT_TRUE(c.tables[0].monotone);
  EXPECT_EQ(c.tables[0].at_most, "fa.torque");
  EXPECT_EQ(c.tables[0].fixed_knots, std::vector<std::string>{"0 rpm"});
  EXPECT_EQ(c.objective.fn, 10);
  EXPECT_EQ(c.solver.global, GlobalAlgorithm::Crs2);
  EXPECT_EQ(c.solver.multistart, 4);
  EXPECT_EQ(c.solver.seed, 42u);
  EXPECT_EQ(c.targets.fn_pct, 5);
  try {
    ParseCalibConfig("model: m.yaml\ndataset: d.truth.yaml\nparameters: [{path: a, lower: 1, upper: 2}]\n", "c.yaml", "");
    FAIL() << "truth file accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(std::string(e.what()), HasSubstr("'d.truth.yaml' is a truth sidecar; fitting never reads truth files"));
  }
  try {
    ParseCalibConfig("model: m.yaml\ndataset: d.h5\nparameters: [{path: a, lower: 1, upper: 2}]\nsolver: {global: pso}\n",
                     "c.yaml", "");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(std::string(e.what()), HasSubstr("global must be none, crs2, isres, mlsl or direct (got 'pso')"));
  }
}

// objective.mode_gate: the relative fn change allowed between neighbouring speeds when the mode is
// tracked (default 0.15, TrackOptions); one_stage_cd_locked's mode moves 17 % and 23 %.
TEST(CalibrationConfig, ModeGateDefaultsToTrackOptionsAndMustBePositive) {
  const std::string head = "model: m.yaml\ndataset: d.h5\nparameters: [{path: a, lower: 1, upper: 2}]\n";
  EXPECT_EQ(ParseCalibConfig(head, "c.yaml", "").objective.mode_gate, modal::TrackOptions{}.max_relative_frequency_change);
  EXPECT_EQ(ParseCalibConfig(head + "objective: {magnitude_db: 1, mode_gate: 0.3}\n", "c.yaml", "").objective.mode_gate, 0.3);
  try {
    ParseCalibConfig(head + "objective: {magnitude_db: 1, mode_gate: 0}\n", "c.yaml", "");
    FAIL() << "mode_gate 0 accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(std::string(e.what()), HasSubstr("mode_gate must be a positive relative frequency change (got 0)"));
  }
}

// objective.track: named bands of further modes compare tracks, as [lo, hi] or {band, gate};
// a bad form, name, band or gate is one line naming the key.
TEST(CalibrationConfig, TrackedModesAreNamedBandsWithAnOptionalGate) {
  const std::string head = "model: m.yaml\ndataset: d.h5\nparameters: [{path: a, lower: 1, upper: 2}]\n";
  const auto ob =
      ParseCalibConfig(head + "objective: {magnitude_db: 1, track: {shaft: [80, 100], cpa_upper: {band: [35, 80], gate: 0.3}}}\n",
                       "c.yaml", "")
          .objective;
  ASSERT_EQ(ob.track.size(), 2u);
  EXPECT_EQ(ob.track[0].name, "shaft");  // in the file's order
  EXPECT_EQ(ob.track[0].band.lo_Hz, 80);
  EXPECT_FALSE(ob.track[0].gate);
  EXPECT_EQ(ob.track[1].name, "cpa_upper");
  EXPECT_EQ(ob.track[1].band.hi_Hz, 80);
  EXPECT_EQ(ob.track[1].gate, 0.3);
  for (const auto& [text, message] : std::vector<std::pair<std::string, std::string>>{
           {"track: [80, 100]", "track is a map of named bands"},
           {"track: {shaft: [100, 80]}", "band lower edge 100 Hz must be below the upper edge 80 Hz"},
           {"track: {shaft: {band: [80, 100], gate: -1}}", "gate must be a positive relative frequency change (got -1)"},
           {"track: {shaft: {band: [80, 100], width: 2}}", "width"},
           {"track: {a.b: [80, 100]}", "track: 'a.b' is no mode name (letters, digits, '_' and '-' only)"},
       }) {
    try {
      ParseCalibConfig(head + "objective: {magnitude_db: 1, " + text + "}\n", "c.yaml", "");
      ADD_FAILURE() << text << " accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_THAT(std::string(e.what()), HasSubstr(message)) << text;
      EXPECT_THAT(std::string(e.what()), HasSubstr("c.yaml")) << text;
    }
  }
}

// The open converters' low-pass terms: lowpass_gain_below sets where the 0 Hz gain is extrapolated
// from and is required by the cutoff and low_frequency_gain weights.
TEST(CalibrationConfig, LowPassTermsNeedAPositiveGainBand) {
  const std::string head = "model: m.yaml\ndataset: d.h5\nparameters: [{path: a, lower: 1, upper: 2}]\n";
  const auto ob = ParseCalibConfig(head + "objective: {magnitude_db: 1, cutoff: 100, low_frequency_gain: 2, lowpass_gain_below: 3 Hz}\n",
                                   "c.yaml", "")
                      .objective;
  EXPECT_EQ(ob.cutoff, 100);
  EXPECT_EQ(ob.low_frequency_gain, 2);
  ASSERT_TRUE(ob.lowpass_gain_below_Hz);
  EXPECT_EQ(*ob.lowpass_gain_below_Hz, 3);
  // a cut-off weight alone is a valid objective
  EXPECT_EQ(ParseCalibConfig(head + "objective: {cutoff: 1, lowpass_gain_below: 2 Hz}\n", "c.yaml", "").objective.cutoff, 1);
  for (const auto& [text, msg] : std::vector<std::pair<std::string, std::string>>{
           {"objective: {magnitude_db: 1, cutoff: 100}\n", "cutoff and low_frequency_gain terms need 'lowpass_gain_below: F Hz'"},
           {"objective: {magnitude_db: 1, low_frequency_gain: 1}\n", "need 'lowpass_gain_below: F Hz'"},
           {"objective: {magnitude_db: 1, lowpass_gain_below: -3 Hz}\n", "lowpass_gain_below must be a positive frequency (got -3 Hz)"},
           {"objective: {magnitude_db: 1, cutoff: -1, lowpass_gain_below: 3 Hz}\n", "weight must be >= 0 (got -1)"}}) {
    try {
      ParseCalibConfig(head + text, "c.yaml", "");
      ADD_FAILURE() << text << " accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_THAT(std::string(e.what()), HasSubstr(msg)) << text;
    }
  }
}

// Each CALIB text is refused with an error containing its message.
void ExpectRejected(const std::string& head, const std::vector<std::pair<std::string, std::string>>& cases) {
  for (const auto& [text, msg] : cases) {
    try {
      ParseCalibConfig(head + text, "c.yaml", "");
      ADD_FAILURE() << text << " accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_THAT(std::string(e.what()), HasSubstr(msg)) << text;
    }
  }
}

// solver.jacobian (parallel | plain | linear) and solver.differences (forward | central).
TEST(CalibrationConfig, JacobianAndDifferencesAreCheckedByName) {
  const std::string head = "model: m.yaml\ndataset: d.h5\nparameters: [{path: a, lower: 1, upper: 2}]\n";
  const CalibConfig d = ParseCalibConfig(head, "c.yaml", "");
  EXPECT_EQ(d.solver.jacobian, JacobianKind::Parallel);
  EXPECT_EQ(d.solver.differences, Differences::Default);  // forward in linear mode, central in time mode
  const CalibConfig c = ParseCalibConfig(head + "solver: {jacobian: linear, differences: central}\n", "c.yaml", "");
  EXPECT_EQ(c.solver.jacobian, JacobianKind::Linear);
  EXPECT_EQ(c.solver.differences, Differences::Central);
  ExpectRejected(head, {
      {"solver: {jacobian: analytic}\n", "c.yaml:4: solver.jacobian: jacobian must be 'parallel', 'plain' or 'linear' (got 'analytic')"},
      {"solver: {differences: backward}\n", "c.yaml:4: solver.differences: differences must be 'forward' or 'central' (got 'backward')"},
      {"solver: {method: surrogate}\n", "c.yaml:4: solver.method: method 'surrogate' corrects the linear model by the virtual test: it needs mode: time"},
      {"solver: {method: dogleg}\n", "c.yaml:4: solver.method: method must be 'lm' or 'surrogate' (got 'dogleg')"}});
  EXPECT_EQ(d.solver.method, SolverMethod::Lm);
  const CalibConfig t = ParseCalibConfig(head + "plan: p.yaml\nmode: time\nsolver: {method: surrogate}\n", "c.yaml", "");
  EXPECT_EQ(t.solver.method, SolverMethod::Surrogate);
}

// polish: keys, the errors, and the polish's problem: held parameters leave the free set and keep
// the linear fit's values in the polish's model; the objective may be replaced.
TEST(CalibrationConfig, PolishHoldsParametersAtTheLinearFitAndMayChangeTheObjective) {
  const std::string head = "model: " + ModelPath("dyno_2dof") + "\ndataset: d.h5\nplan: p.yaml\n" +
                           "parameters: [{path: shaft.stiffness, lower: 900 Nm/rad, upper: 1700 Nm/rad},\n"
                           "             {path: shaft.damping, lower: 0.01 Nm s/rad, upper: 1 Nm s/rad}]\n";
  const CalibConfig c = ParseCalibConfig(
      head + "polish: {mode: time, bands: [20, 25], hold: [shaft.damping], objective: {magnitude_db: 2}, max_iterations: 4,\n"
             "         method: surrogate, steady_state: settle}\n",
      "c.yaml", "");
  ASSERT_TRUE(c.polish.enabled);
  EXPECT_FALSE(c.polish.periodic);
  EXPECT_EQ(c.polish.hold, std::vector<std::string>{"shaft.damping"});
  ASSERT_TRUE(c.polish.objective);
  EXPECT_EQ(c.polish.objective->magnitude_db, 2);
  ExpectRejected(head, {
      {"polish: {mode: time, hold: [shaft.stifness]}\n", "'shaft.stifness' is not a free parameter or table of this CALIB"},
      {"polish: {mode: frequency}\n", "polish mode must be 'time' (got 'frequency')"},
      {"polish: {mode: time, jacobian: plain}\n", "polish jacobian must be 'linear' or 'parallel' (got 'plain')"},
      {"polish: {mode: time, method: newton}\n", "polish method must be 'lm' or 'surrogate' (got 'newton')"},
      {"polish: {mode: time, steady_state: transient}\n", "must be 'periodic' or 'settle' (got 'transient')"},
      {"mode: time\npolish: {mode: time}\n", "a polish follows a linear fit (mode: linear)"}});
  // the polish's problem from a "fit" whose damping is 0.25 Nm s/rad
  const models::Model truth = models::LoadModel(ModelPath("dyno_2dof"));
  CalibConfig lc = c;
  lc.source = "c.yaml";
  lc.polish.enabled = false;
  const Problem lp(lc, models::LoadModel(ModelPath("dyno_2dof")), testing::PerfectDataset(truth, {0}, testing::Tones(5, 40, 0.5)));
  FitResult fit;
  fit.value_si = {1290.0, 0.25};
  const std::vector<double> u = {lp.ToScaled(0, 1290.0), lp.ToScaled(1, 0.25)};
  fit.full_params_si = lp.FullParams(u.data());
  const CalibConfig pc = PolishCalibConfig(c, lp, fit);
  EXPECT_EQ(pc.mode, EvalMode::Time);
  ASSERT_EQ(pc.parameters.size(), 1u);
  EXPECT_EQ(pc.parameters[0].path, "shaft.stiffness");
  ASSERT_EQ(pc.initial_si.size(), 1u);
  EXPECT_EQ(pc.initial_si[0].second, 1290.0);
  EXPECT_EQ(pc.objective.magnitude_db, 2);
  EXPECT_EQ(pc.bands.size(), 1u);
  EXPECT_EQ(pc.solver.max_iterations, 4);
  EXPECT_EQ(pc.solver.method, SolverMethod::Surrogate);
  EXPECT_FALSE(pc.polish.periodic);  // the time-mode problem keeps the CALIB's steady state
  // the fit's tracked modes (compare's, no fit term) carry into a replaced objective, those
  // outside the polish's bands (20-25 Hz) dropped: a polish never refuses a mode the fit tracks
  CalibConfig tc = c;
  tc.objective.track = {{"inband", {21, 24}, std::nullopt}, {"outside", {30, 40}, 0.3}};
  const CalibConfig tpc = PolishCalibConfig(tc, lp, fit);
  ASSERT_EQ(tpc.objective.track.size(), 1u);
  EXPECT_EQ(tpc.objective.track[0].name, "inband");
  EXPECT_EQ(tpc.objective.magnitude_db, 2);
  const models::Model pm = FittedModel(lp, fit);
  EXPECT_DOUBLE_EQ(pm.parameters.Get("shaft.damping"), 0.25);
  EXPECT_DOUBLE_EQ(pm.parameters.Get("shaft.stiffness"), 1290.0);
}

TEST(CalibrationSolver, LatinHypercubeIsDeterministicAndStratified) {
  const auto a = LatinHypercube(5, {0, 10}, {1, 20}, 9), b = LatinHypercube(5, {0, 10}, {1, 20}, 9);
  EXPECT_EQ(a, b);
  std::vector<int> hits(5, 0);
  for (const auto& x : a) hits[static_cast<size_t>(x[0] * 5)]++;
  EXPECT_EQ(hits, std::vector<int>(5, 1));
  EXPECT_NE(LatinHypercube(5, {0, 10}, {1, 20}, 10), a);
}

TEST(CalibrationSolver, NonConvergenceIsReported) {
  const models::Model truth = models::LoadModel(ModelPath("dyno_2dof"));
  const data::Dataset ds = Synthesize(truth, {0}, 5, 60, 0.5);
  CalibConfig c = Base("dyno_2dof");
  c.parameters = {Param("shaft.stiffness", "950 Nm/rad", "900 Nm/rad", "1700 Nm/rad"),
                  Param("shaft.damping", "0.9 Nm s/rad", "0.05 Nm s/rad", "1 Nm s/rad")};
  c.solver.max_iterations = 1;
  const Problem p(c, models::LoadModel(c.model_path), ds);
  const FitResult r = RunFit(p);
  EXPECT_FALSE(r.converged);
  EXPECT_THAT(r.termination, HasSubstr("NO_CONVERGENCE"));
  const auto j = nlohmann::json::parse(FitJson(p, r));
  EXPECT_FALSE(j["converged"].get<bool>());
  EXPECT_THAT(FormatSummary(p, r), HasSubstr("NOT CONVERGED"));
}

TEST(CalibrationOutputs, FittedModelReloadsWithTheFittedValuesAndFilesAreComplete) {
  const models::Model truth = models::LoadModel(ModelPath("dyno_2dof"));
  const data::Dataset ds = Synthesize(truth, {0, 1000}, 5, 60, 0.25);
  CalibConfig c = Base("dyno_2dof");
  c.parameters = {Param("shaft.stiffness", "1200 Nm/rad", "900 Nm/rad", "1700 Nm/rad"),
                  Param("shaft.damping", "0.3 Nm s/rad", "0.05 Nm s/rad", "1 Nm s/rad"),
                  Param("J1.inertia", "0.07 kg m^2", "0.03 kg m^2", "0.15 kg m^2"),
                  Param("J2.inertia", "1.37 kg m^2", "0.5 kg m^2", "3 kg m^2")};
  c.objective.fn = 1;
  c.objective.zeta = 1;
  const Problem p(c, models::LoadModel(c.model_path), ds);
  const FitResult r = RunFit(p);
  const auto dir = std::filesystem::temp_directory_path() / "ttfit_calib_test_out";
  std::filesystem::remove_all(dir);
  WriteFitOutputs(dir.string(), p, r);
  const models::Model fitted = models::LoadModel((dir / "fitted_model.yaml").string());
  for (size_t j = 0; j < p.parameters().size(); ++j) {
    EXPECT_NEAR(fitted.parameters.Get(p.parameters()[j].name) / r.value_si[j], 1, 1e-9);
  }
  std::ifstream in(dir / "fit.json");
  const auto js = nlohmann::json::parse(in);
  for (const char* key : {"parameters", "modal", "rms_error_db", "cost", "converged", "aic", "bic", "warnings"}) {
    EXPECT_TRUE(js.contains(key)) << key;
  }
  EXPECT_EQ(js["modal"].size(), 2u);
  EXPECT_NEAR(js["modal"][0]["fn_error_pct"].get<double>(), 0, 0.5);
  EXPECT_TRUE(std::filesystem::exists(dir / "parameters.csv"));
  EXPECT_TRUE(std::filesystem::exists(dir / "modal_errors.csv"));
  EXPECT_FALSE(std::filesystem::exists(dir / "fit.json.tmp"));
  // J1, J2, K are only identifiable up to a common scale with a TTFRF of torque ratio: the
  // covariance must say so instead of failing.
  bool direction = false;
  for (const auto& w : r.warnings) direction = direction || w.find("weakly identified direction") != std::string::npos;
  EXPECT_TRUE(direction) << FormatSummary(p, r);
}

}  // namespace
}  // namespace ttfit::calibration

namespace ttfit::calibration {
namespace {

// Friction vs speed (describing function) in parallel with the dyno shaft; a 4-knot table fitted
// from five seeded starts recovers every knot within 10 %.
TEST(CalibrationRecovery, FrictionTableKnotsFromFiveStarts) {
  const std::string yaml = R"(model: fric
nodes: {J1: {inertia: 0.07 kg m^2}, J2: {inertia: 1.37 kg m^2}}
elements:
  shaft: {type: spring_damper, between: [J1, J2], stiffness: 1295.7 Nm/rad, damping: 0.18 Nm s/rad}
  fric: {type: friction, between: [J1, J2], slip_speed: 0.3 rad/s, torque: {table: {speed: [500 rpm, 1000 rpm, 1500 rpm, 2000 rpm], torque: [1 Nm, 1.5 Nm, 2 Nm, 3 Nm]}}}
excitation: {node: J1}
sensors: {T_shaft: {torque_of: shaft}}
ttfrf: {output: T_shaft}
)";
  const models::Model truth = models::LoadModelFromString(yaml, "fric.yaml");
  const data::Dataset ds = Synthesize(truth, {750, 1250, 1500, 2000}, 14, 32, 1.0);
  CalibConfig c = Base("dyno_2dof");
  TableConfig t;
  t.prefix = "fric.torque";
  t.lower = "0.2 Nm";
  t.upper = "6 Nm";
  t.where = "calib.yaml: tables[0]";
  c.tables = {t};
  c.solver.multistart = 5;
  c.solver.include_initial = false;
  c.solver.seed = 21;
  const Problem p(c, models::LoadModelFromString(yaml, "fric.yaml"), ds);
  const FitResult r = RunFit(p);
  EXPECT_TRUE(r.converged) << r.termination;
  ExpectRecovery(p, r, {1, 1.5, 2, 3}, {0.1, 0.1, 0.1, 0.1});
  std::printf("friction knots: %.4f %.4f %.4f %.4f Nm (truth 1 1.5 2 3), %ld evaluations, %.3f s\n", r.value_si[0],
              r.value_si[1], r.value_si[2], r.value_si[3], r.evaluations, r.wall_s);
}

}  // namespace
}  // namespace ttfit::calibration
