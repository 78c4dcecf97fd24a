// calibration::Fit, the workflow as one call: the same optimum as `ttfit fit` before it
// existed, warm starts and held parameters, the summary (termination, the first failed
// evaluation with its point, tone and parameter values, the NLopt result), observer callbacks
// and stop requests.
#include "estimation/calibration/fit.hpp"
#include "tests/estimation/calibration/synthetic_helpers.hpp"
#include "models/model_loader.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <atomic>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

namespace ttfit::calibration {
namespace {

using ::testing::HasSubstr;
namespace fs = std::filesystem;

std::string DynoCalib() { return std::string(TTFIT_SOURCE_DIR) + "/configs/campaigns/dyno_2dof/calibrate.yaml"; }

double ValueOf(const Problem& p, const FitResult& r, const std::string& name) {
  for (size_t j = 0; j < p.parameters().size(); ++j) {
    if (p.parameters()[j].name == name) return r.value_si[j];
  }
  ADD_FAILURE() << "not a free parameter: " << name;
  return std::numeric_limits<double>::quiet_NaN();
}

struct Recorder final : FitObserver {
  std::vector<std::string> lines;
  int linear_done = 0;
  long stop_after_polls = -1;  // < 0: never stop
  std::atomic<long> polls{0};
  void OnProgress(const std::string& line) override { lines.push_back(line); }
  void OnLinearStageDone(const Problem&, const FitResult&) override { ++linear_done; }
  bool ShouldStop() override { return stop_after_polls >= 0 && ++polls > stop_after_polls; }
};

// The optimum `ttfit fit configs/campaigns/dyno_2dof/calibrate.yaml` reported before Fit()
// existed (fit.json of commit e0731df: cost 2.108335e-04, 3 starts, 329 evaluations).
constexpr double kDynoCost = 2.1083346296253724e-04, kDynoK = 1267.438438479764, kDynoC = 0.17599590461944384,
                 kDynoJ1 = 0.06847296466770432;

TEST(CalibrationFit, Dyno2DofCampaignReachesTheOptimumOfTheCliBeforeIt) {
  CalibConfig c = LoadCalibConfig(DynoCalib());
  ASSERT_TRUE(fs::exists(c.dataset_path)) << "shipped dataset missing";
  Recorder rec;
  const FitOutcome out = Fit(c, models::LoadModel(c.model_path), data::ReadDataset(c.dataset_path), {}, &rec);
  ASSERT_TRUE(out.summary.converged()) << out.summary.BriefReport();
  EXPECT_STREQ(TerminationName(out.summary.termination), "CONVERGED");
  EXPECT_FALSE(out.polished());
  EXPECT_EQ(rec.linear_done, 0);
  EXPECT_NEAR(out.result.cost / kDynoCost, 1, 1e-7);
  EXPECT_NEAR(ValueOf(*out.problem, out.result, "shaft.stiffness") / kDynoK, 1, 1e-7);
  EXPECT_NEAR(ValueOf(*out.problem, out.result, "shaft.damping") / kDynoC, 1, 1e-7);
  EXPECT_NEAR(ValueOf(*out.problem, out.result, "J1.inertia") / kDynoJ1, 1, 1e-7);
  EXPECT_EQ(out.result.starts.size(), 3u);
  // the progress lines `ttfit fit` printed on stderr, now through the observer
  ASSERT_FALSE(rec.lines.empty());
  EXPECT_EQ(rec.lines.front(), "fit: start 1/3  iteration   0  cost 2.321346e+01");
  EXPECT_EQ(out.summary.failed_evaluations, 0);
  const auto j = nlohmann::json::parse(FitJson(*out.problem, out.result));
  EXPECT_EQ(j["termination"], "CONVERGED");
  EXPECT_THAT(j["message"].get<std::string>(), HasSubstr("CONVERGENCE: Parameter tolerance reached"));
  EXPECT_TRUE(j["converged"].get<bool>());
  EXPECT_EQ(j["starts"][0]["termination"], "CONVERGED");
}

TEST(CalibrationFit, WarmStartAndHeldParameters) {
  CalibConfig c = LoadCalibConfig(DynoCalib());
  ASSERT_TRUE(fs::exists(c.dataset_path)) << "shipped dataset missing";
  c.solver.progress = false;
  c.solver.multistart = 1;
  const data::Dataset ds = data::ReadDataset(c.dataset_path);
  {
    // warm start at the optimum: one start, there at once
    FitOptions o;
    o.initial_si = {{"shaft.stiffness", kDynoK}, {"shaft.damping", kDynoC}, {"J1.inertia", kDynoJ1}};
    const FitOutcome out = Fit(c, models::LoadModel(c.model_path), ds, o);
    ASSERT_TRUE(out.summary.converged()) << out.summary.BriefReport();
    ASSERT_EQ(out.result.starts.size(), 1u);
    EXPECT_NEAR(out.result.starts[0].start_si[0] / kDynoK, 1, 1e-12);
    EXPECT_LE(out.result.starts[0].iterations, 2);
    EXPECT_NEAR(ValueOf(*out.problem, out.result, "shaft.stiffness") / kDynoK, 1, 1e-6);
    EXPECT_NEAR(out.result.cost / kDynoCost, 1, 1e-6);
  }
  {
    // J1 held at the as-built 0.07 kg m^2 (Table 2.1), J2 at the design 1.34: K and C fitted.
    // The TTFRF fixes K/Jr (the 22 Hz mode), so K scales with Jr.
    FitOptions o;
    o.hold = {"J1.inertia"};
    o.initial_si = {{"J1.inertia", 0.07}};
    const FitOutcome out = Fit(c, models::LoadModel(c.model_path), ds, o);
    ASSERT_TRUE(out.summary.converged()) << out.summary.BriefReport();
    ASSERT_EQ(out.problem->parameters().size(), 2u);
    EXPECT_DOUBLE_EQ(out.problem->model().parameters.Get("J1.inertia"), 0.07);
    const double j2 = out.problem->model().parameters.Get("J2.inertia");
    const double jr_free = kDynoJ1 * j2 / (kDynoJ1 + j2), jr_held = 0.07 * j2 / (0.07 + j2);
    EXPECT_NEAR(ValueOf(*out.problem, out.result, "shaft.stiffness") / (kDynoK / jr_free * jr_held), 1, 0.005);
    EXPECT_GT(out.result.cost, kDynoCost);  // less freedom
  }
  {
    FitOptions o;
    o.hold = {"J2.inertia"};
    try {
      (void)Fit(c, models::LoadModel(c.model_path), ds, o);
      ADD_FAILURE() << "holding a parameter that is not free was accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_THAT(e.what(), HasSubstr("hold: 'J2.inertia' is not a free parameter"));
    }
    o.hold.clear();
    o.initial_si = {{"shaft.stiffness", 5000}};
    EXPECT_THROW((void)Fit(c, models::LoadModel(c.model_path), ds, o), std::invalid_argument);  // outside [600, 2500]
  }
}

// The sensor is the structural damper of the shaft, whose torque is zero with loss factor 0:
// the fit starts on that bound, the TTFRF magnitude is 0 at every tone, and the summary says
// where: the point, the first tone and the parameter values.
TEST(CalibrationFit, AFailedEvaluationIsNamedWithItsPointToneAndParameters) {
  const std::string yaml = R"(model: lossy
nodes: {J1: {inertia: 0.07 kg m^2}, J2: {inertia: 1.37 kg m^2}}
elements:
  shaft: {type: spring_damper, between: [J1, J2], stiffness: 1295.7 Nm/rad, damping: 0.18 Nm s/rad}
  loss: {type: structural_damper, across: shaft, loss_factor: 0.02, reference: 70 Hz}
excitation: {node: J1}
sensors: {T_loss: {torque_of: loss}}
ttfrf: {output: T_loss}
)";
  const models::Model truth = models::LoadModelFromString(yaml, "lossy.yaml");
  CalibConfig c;
  c.source = "calib.yaml";
  c.model_path = "lossy.yaml";
  c.dataset_path = "synthetic.h5";
  c.solver.progress = false;
  ParameterConfig p;
  p.path = "loss.loss_factor";
  p.initial = "0";
  p.lower = "0";
  p.upper = "0.1";
  p.where = "calib.yaml: parameters[0]";
  c.parameters = {p};
  const FitOutcome out =
      Fit(c, models::LoadModelFromString(yaml, "lossy.yaml"), testing::PerfectDataset(truth, {0}, testing::Tones(5, 40, 1)));
  EXPECT_FALSE(out.summary.converged());
  EXPECT_EQ(out.summary.termination, Termination::kBadStart) << out.summary.BriefReport();
  EXPECT_THAT(out.summary.message, HasSubstr("the model cannot be evaluated at the start"));
  EXPECT_THAT(out.summary.message, HasSubstr("point '0rpm' (0 rpm)"));
  EXPECT_THAT(out.summary.message, HasSubstr("at 5 Hz"));
  EXPECT_THAT(out.summary.message, HasSubstr("loss.loss_factor = 0"));
  ASSERT_TRUE(out.summary.first_failure);
  EXPECT_GT(out.summary.failed_evaluations, 0);
  EXPECT_EQ(out.summary.message.find('\n'), std::string::npos);
  const auto j = nlohmann::json::parse(FitJson(*out.problem, out.result));
  EXPECT_EQ(j["termination"], "BAD_START");
  EXPECT_THAT(j["message"].get<std::string>(), HasSubstr("at 5 Hz"));
  EXPECT_FALSE(j["converged"].get<bool>());
}

// polish: the linear stage, OnLinearStageDone once, then the time-domain polish from its optimum
// (dyno_2dof is linear, so the virtual test stays there).
TEST(CalibrationFit, PolishRunsAfterTheLinearStageAndKeepsIt) {
  CalibConfig c = LoadCalibConfig(DynoCalib());
  ASSERT_TRUE(fs::exists(c.dataset_path)) << "shipped dataset missing";
  c.solver.multistart = 1;
  c.polish.enabled = true;
  c.polish.bands = {{18, 26}};
  c.polish.max_iterations = 5;
  c.polish.hold = {"J1.inertia"};
  Recorder rec;
  const FitOutcome out = Fit(c, models::LoadModel(c.model_path), data::ReadDataset(c.dataset_path), {}, &rec);
  ASSERT_TRUE(out.polished());
  EXPECT_EQ(rec.linear_done, 1);
  ASSERT_TRUE(out.linear_result->converged) << out.linear_result->summary.BriefReport();
  EXPECT_NEAR(out.linear_result->cost / kDynoCost, 1, 1e-7);
  EXPECT_EQ(out.problem->config().mode, EvalMode::Time);
  EXPECT_EQ(out.problem->parameters().size(), 2u);  // J1 held at the linear fit's value
  EXPECT_DOUBLE_EQ(out.problem->model().parameters.Get("J1.inertia"),
                   ValueOf(*out.linear_problem, *out.linear_result, "J1.inertia"));
  ASSERT_TRUE(out.summary.converged()) << out.summary.BriefReport();
  EXPECT_THAT(out.summary.message, HasSubstr("time-domain polish: "));
  EXPECT_NEAR(ValueOf(*out.problem, out.result, "shaft.stiffness") / kDynoK, 1, 1e-3);
  const auto j = nlohmann::json::parse(FitJson(*out.problem, out.result, {out.linear_problem.get(), &*out.linear_result}));
  EXPECT_EQ(j["linear_fit"]["termination"], "CONVERGED");
  EXPECT_EQ(j["mode"], "time");
}

// A model that cannot be evaluated at the initial values at all (a mean torque on the free-free
// dyno has no steady state) is refused before solving, with the point, the model's own reason
// and the parameter values.
TEST(CalibrationFit, AModelThatFailsAtTheInitialValuesIsRefusedNamingThePoint) {
  const std::string model = std::string(TTFIT_SOURCE_DIR) + "/configs/models/dyno_2dof.yaml";
  const models::Model truth = models::LoadModel(model);
  data::Dataset ds = testing::PerfectDataset(truth, {0}, testing::Tones(5, 40, 1));
  ds.points[0].mean_torque_Nm = 50;
  CalibConfig c;
  c.source = "calib.yaml";
  c.model_path = model;
  c.dataset_path = "synthetic.h5";
  c.solver.progress = false;
  ParameterConfig p;
  p.path = "shaft.stiffness";
  p.lower = "900 Nm/rad";
  p.upper = "1700 Nm/rad";
  p.where = "calib.yaml: parameters[0]";
  c.parameters = {p};
  try {
    (void)Fit(c, models::LoadModel(model), ds);
    ADD_FAILURE() << "no error";
  } catch (const std::invalid_argument& e) {
    ADD_FAILURE() << "bad input? " << e.what();
  } catch (const std::runtime_error& e) {
    const std::string m = e.what();
    EXPECT_THAT(m, HasSubstr("calib.yaml: the model cannot be evaluated at the initial values: point '0rpm' (0 rpm): "));
    EXPECT_THAT(m, HasSubstr("no steady state"));
    EXPECT_THAT(m, HasSubstr("(at shaft.stiffness = 1295.7 Nm/rad)"));
    EXPECT_EQ(m.find('\n'), std::string::npos);
  }
}

TEST(CalibrationFit, TheGlobalSearchRecordsItsNloptResult) {
  CalibConfig c = LoadCalibConfig(DynoCalib());
  ASSERT_TRUE(fs::exists(c.dataset_path)) << "shipped dataset missing";
  c.solver.progress = false;
  c.solver.multistart = 1;
  c.solver.global = GlobalAlgorithm::Crs2;
  c.solver.global_max_evaluations = 150;
  const FitOutcome out = Fit(c, models::LoadModel(c.model_path), data::ReadDataset(c.dataset_path));
  EXPECT_EQ(out.summary.nlopt_result, "NLOPT_MAXEVAL_REACHED");
  ASSERT_TRUE(out.summary.nlopt_cost);
  EXPECT_GE(*out.summary.nlopt_cost, out.result.cost * (1 - 1e-9));  // LM polishes the global result
  EXPECT_TRUE(out.summary.converged()) << out.summary.BriefReport();
  const auto j = nlohmann::json::parse(FitJson(*out.problem, out.result));
  EXPECT_EQ(j["global_search"]["nlopt_result"], "NLOPT_MAXEVAL_REACHED");
  EXPECT_EQ(j["global_search"]["algorithm"], "crs2");
}

TEST(CalibrationFit, AStopRequestEndsTheFitWithUserInterrupt) {
  CalibConfig c = LoadCalibConfig(DynoCalib());
  ASSERT_TRUE(fs::exists(c.dataset_path)) << "shipped dataset missing";
  Recorder rec;
  rec.stop_after_polls = 3;
  const FitOutcome out = Fit(c, models::LoadModel(c.model_path), data::ReadDataset(c.dataset_path), {}, &rec);
  EXPECT_EQ(out.summary.termination, Termination::kUserInterrupt) << out.summary.BriefReport();
  EXPECT_FALSE(out.result.converged);
  EXPECT_LT(out.result.starts.size(), 3u);  // the remaining starts did not run
  EXPECT_EQ(out.result.value_si.size(), 3u);
}

}  // namespace
}  // namespace ttfit::calibration
