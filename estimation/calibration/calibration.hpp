// Calibration of a model against measured TTFRFs (docs/calibration_format.md):
//   CalibConfig  - the CALIB.yaml setup (model, dataset, points, bands, free parameters,
//                  fitted tables, objective weights, evaluation mode, solver, targets),
//   Problem      - the validated problem: free parameters in scaled coordinates, per-point
//                  data cached once, residuals (thread-safe, evaluated through one
//                  PointEvaluator interface: linear or time domain),
//   RunFit       - multistart (seeded Latin hypercube) / NLopt global search, Ceres LM with
//                  bounds in an active-set loop, covariance from the Jacobian's SVD, AIC/BIC,
//                  modal errors; PolishCalibConfig / FittedModel set up a time-domain polish,
//   WriteFitOutputs - fit.json, fit.mat, parameters.csv, modal_errors.csv, fitted_model.yaml.
// Every bad-input rule throws std::invalid_argument with one line naming the CALIB file and key
// before any solving starts. No calibration code ever opens a "*.truth.yaml" file.
#pragma once

#include "estimation/data/dataset.hpp"
#include "estimation/modal/modal.hpp"
#include "estimation/signal/test_plan.hpp"
#include "models/linear.hpp"
#include "models/network.hpp"

#include <Eigen/Dense>

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace ttfit::calibration {

struct FitResult;

enum class Scale { Linear, Log };
enum class EvalMode { Linear, Time };

struct ParameterConfig {
  std::string path;                   // model parameter path, e.g. "shaft.stiffness"
  std::string initial;                // quantity text ("17 Nm/deg"); "" = the model's value
  std::string lower, upper;           // quantity texts; required
  Scale scale = Scale::Linear;
  std::optional<std::string> prior_mean, prior_sigma;  // Gaussian penalty, quantity texts
  // A CALIB with builds: (a joint fit): the builds that hold this parameter (empty: every
  // build), and whether each of them has its own value ("path@build") instead of one shared.
  std::vector<std::string> builds;
  bool per_build = false;
  std::string where;                  // "calib.yaml:12: parameters[0]" for messages
};

struct TableConfig {
  std::string prefix;                 // "damper_fric.torque": every knot "<prefix>[i]" is fitted
  std::optional<std::string> lower, upper;  // bounds of every knot (default 0 .. 10 x max knot)
  Scale scale = Scale::Linear;
  double smoothness = 0;              // weight of first-difference penalty between knots
  bool monotone = false;              // penalise decreasing knots
  std::string at_most;                // prefix of another fitted table: penalise a knot above that
                                      // table's knot at the same speed ("" = no ordering)
  std::vector<std::string> fixed_knots;  // knot speeds (quantity texts) held at the model's value
  std::vector<std::string> builds;    // joint fit: as ParameterConfig::builds
  bool per_build = false;             // joint fit: as ParameterConfig::per_build
  std::string where;
};

struct ObjectiveConfig {
  double magnitude_db = 1;            // TTFRF log-magnitude residuals (dB), x sqrt(coherence)
  double phase_deg = 0;               // phase residuals (deg), wrapped to +-180
  double fn = 0;                      // relative fn residual (fn_model/fn_test - 1), per point
  double zeta = 0;                    // relative zeta residual, per point
  double antiresonance_order = 0;     // relative tuning-order residual, per point
  double antiresonance_depth = 0;     // valley depth residual (dB), per point
  std::optional<modal::FrequencyBand> mode_band;          // where the tracked mode lies
  double mode_gate = 0.15;            // largest relative fn change between neighbouring speeds
                                      // when the mode is tracked across points (TrackOptions)
  std::optional<modal::FrequencyBand> antiresonance_band; // where the valley lies: Hz, or orders
  bool antiresonance_in_orders = false;  // `antiresonance_orders: [lo, hi]` (a CPA's notch moves
                                         // with speed: its band in orders of the point's speed)
  // Open converters (low-pass TTFRF): the -3 dB cut-off (relative residual) and the
  // low-frequency gain (dB residual), both by modal::ComputeCutoff with the gain extrapolated to
  // 0 Hz from the tones at or below lowpass_gain_below_Hz; the features are computed (and shown
  // by compare) whenever lowpass_gain_below_Hz is set.
  double cutoff = 0;
  double low_frequency_gain = 0;
  std::optional<double> lowpass_gain_below_Hz;
  // Further resonances compare tracks across the points beside the fitted mode (`track: {name:
  // [lo, hi], ...}` or `name: {band: [lo, hi], gate: G}`, e.g. a CPA's upper resonance, which
  // moves with speed): fn, zeta and peak level per point and their trends; no fit term.
  struct TrackedBand {
    std::string name;
    modal::FrequencyBand band;
    std::optional<double> gate;  // its own mode_gate (default: objective.mode_gate)
  };
  std::vector<TrackedBand> track;
};

// The solver's string options, parsed once (config.cpp); ToString gives the CALIB's spelling
// back (fit.json "method", "global_search.algorithm", progress lines).
enum class SolverMethod {
  Lm,         // lm: Ceres Levenberg-Marquardt with bounds
  Surrogate,  // surrogate (time mode): repeated LM fits of the linear model corrected by the
              // virtual test's residuals
};
enum class GlobalAlgorithm { None, Crs2, Isres, Mlsl, Direct };  // NLopt, then LM
enum class JacobianKind {
  Parallel,  // parallel: finite differences with reuse, on solver.threads threads
  Plain,     // plain: Ceres' serial central differences of every residual
  Linear,    // linear (time mode): residuals from the virtual test, Jacobian from the
             // describing-function linear model
};
enum class Differences { Default, Forward, Central };  // Default: forward (linear), central (time)
const char* ToString(SolverMethod m);     // "lm" | "surrogate"
const char* ToString(GlobalAlgorithm g);  // "none" | "crs2" | "isres" | "mlsl" | "direct"
const char* ToString(JacobianKind j);     // "parallel" | "plain" | "linear"
const char* ToString(Differences d);      // "" (default) | "forward" | "central"

struct SolverConfig {
  SolverMethod method = SolverMethod::Lm;
  GlobalAlgorithm global = GlobalAlgorithm::None;
  int multistart = 1;                 // number of LM starts
  std::uint64_t seed = 1;             // Latin-hypercube seed
  bool include_initial = true;        // start 1 is the initial values (rest: hypercube)
  int max_iterations = 100;
  int global_max_evaluations = 2000;
  int threads = 2;                    // finite differences (and, in time mode, points) in parallel
  double fd_step = 0;                 // relative central-difference step; 0 = 1e-6 linear, 1e-4 time
  JacobianKind jacobian = JacobianKind::Parallel;
  Differences differences = Differences::Default;
  bool progress = true;               // progress lines on stderr
};

// An optional time-domain polish after a linear fit (CALIB `polish:`): the same problem in
// mode time, started at the linear optimum, with the linear model's Jacobian by default.
struct PolishConfig {
  bool enabled = false;
  std::vector<modal::FrequencyBand> bands;  // empty = the fit's bands
  JacobianKind jacobian = JacobianKind::Linear;  // Linear | Parallel
  SolverMethod method = SolverMethod::Lm;
  int max_iterations = 10;
  std::vector<std::string> hold;            // parameters / tables held at the linear fit's values
  std::optional<ObjectiveConfig> objective; // default: the fit's objective
  // steady_state: periodic (each record from its periodic state, the default) | settle (each
  // record after the plan's settle time, the virtual test's fallback; for comparisons)
  bool periodic = true;
};

struct Targets {
  double fn_pct = 10;
  double zeta_pct = 20;
};

// One build of a joint calibration (CALIB `builds:`): a model and the dataset measured on that
// hardware, with its own plan, points and bands. Builds share every free parameter they hold
// unless it is `per_build`.
struct BuildConfig {
  std::string name;                   // letters, digits, '_' and '-'; prefixes its point ids ("D/600rpm")
  std::string model_path, dataset_path, plan_path;  // resolved against the CALIB file's folder
  std::vector<std::string> points;    // ids; empty = all
  std::vector<modal::FrequencyBand> bands;  // empty = the CALIB's bands
  std::optional<ObjectiveConfig> objective;  // nullopt = the CALIB's objective (a build whose
                                             // TTFRF lacks a feature the others fit: its own)
  std::string where;                  // "calib.yaml:4: builds[0]" for messages
};

struct CalibConfig {
  std::string source;                 // the CALIB file (messages)
  // A joint calibration over several builds (model + dataset pairs; docs/calibration_format.md
  // "Joint calibration across builds"): model_path, dataset_path, plan_path and points are then
  // empty, and each build has its own. Empty: one model and one dataset.
  std::vector<BuildConfig> builds;
  // Set by the joint Problem on the configuration of each of its builds: the checks that only
  // the builds together can pass (a knot with data in another build, enough residuals for the
  // shared parameters) are left to the joint problem.
  bool part_of_joint = false;
  std::string model_path, dataset_path;   // resolved against the CALIB file's folder
  std::string plan_path;              // the dataset's own test plan (required by mode: time)
  // The model file's text when the model did not come from model_path (a diagnosis candidate,
  // a model patched in memory): fitted_model.yaml is written from it. Empty = read model_path.
  std::optional<std::string> model_text;
  std::string initial_from;           // a previous fit.json: its fitted values are the initial ones
  // Initial values (SI) by parameter name, applied after initial_from (a polish starts here).
  std::vector<std::pair<std::string, double>> initial_si;
  std::vector<std::string> points;    // ids; empty = all
  std::vector<modal::FrequencyBand> bands;  // empty = all tones
  std::vector<ParameterConfig> parameters;
  std::vector<TableConfig> tables;
  ObjectiveConfig objective;
  EvalMode mode = EvalMode::Linear;
  SolverConfig solver;
  Targets targets;
  PolishConfig polish;
};

CalibConfig LoadCalibConfig(const std::string& path);
// Throws std::invalid_argument when `config` is a joint calibration (builds:), which only `ttfit
// fit` solves: `what` names the command ("ttfit compare").
void RequireSingleBuild(const CalibConfig& config, const std::string& what);
// The configuration of build b of a joint CALIB as a CALIB of its own: its model, dataset, plan,
// points and bands, and the free parameters and tables it holds (by their model paths).
CalibConfig BuildCalibConfig(const CalibConfig& joint, size_t b);
// Whether an entry with `builds:` list `builds` (ParameterConfig::builds, TableConfig::builds;
// empty = every build) is held by build `build`.
bool InBuild(const std::vector<std::string>& builds, const std::string& build);
// Every input file the CALIB names (model, dataset, plan, initial_from; a joint one's per build
// too; "" where none): what an output folder must not hold, and its provenance.
std::vector<std::string> CalibInputFiles(const CalibConfig& config);
// base_dir resolves relative model/dataset paths.
CalibConfig ParseCalibConfig(const std::string& yaml_text, const std::string& source, const std::string& base_dir);

// Throws std::invalid_argument when `path` names a truth sidecar (fitting never reads truth).
void RejectTruthFile(const std::string& path, const std::string& where);

struct FreeParameter {
  std::string name;                   // model path; in a joint fit "path@build" when per_build
  int index = 0;                      // in the model's ParameterSet (joint: in the builds' concatenated vector)
  std::vector<int> shared_indices;    // joint: the same parameter in the other builds that share it
  Scale scale = Scale::Linear;
  double initial_si = 0, lower_si = 0, upper_si = 0;
  double ref_si = 1;                  // linear scale: u = value / ref
  std::string user_unit;
  models::Quantity quantity = models::Quantity::Dimensionless;
  std::optional<double> prior_mean_si, prior_sigma_si;
  std::optional<double> table_x;
  std::optional<double> table_lo, table_hi;  // abscissae of the knot's neighbours in the table
  std::vector<int> points;            // points whose residuals depend on it
};

struct PointData {
  std::string id;                     // the dataset's id; in a joint fit "build/id"
  std::string data_id;                // the dataset's id
  int build = 0;                      // joint fit: index into CalibConfig::builds
  double speed_rpm = 0;
  models::OperatingPoint op;          // op.clutch_open: the dataset's clutch (also gates the low-pass features)
  std::vector<double> frequency_Hz;   // tones in band(s)
  std::vector<double> measured_db, measured_mag, phase_deg, sqrt_coherence;
  bool has_phase = false;
  bool has_coherence = false;         // the dataset gave coherence (else sqrt_coherence is all 1)
  // Tracked mode (data): half-power estimate in modal_band
  std::optional<modal::FrequencyBand> modal_band;
  // objective.track's modes (data), in its order: where each was found (nullopt: not found here)
  std::vector<std::optional<modal::FrequencyBand>> tracked_bands;
  std::optional<double> fn_test_Hz, zeta_test;
  std::optional<double> ar_order_test, ar_depth_db_test;
  std::optional<double> cutoff_test_Hz, lf_gain_db_test;  // with objective.lowpass_gain_below_Hz
  std::string lowpass_why_test;       // why they are missing (PointModal::lowpass_why)
  std::optional<double> speed_ratio_test;  // open converters: the dataset's SR (or output/input speed)
  int offset = 0, count = 0;          // residual block
  int plan_point = -1;                // time mode: index of the matching plan point
  // The multi-tone records the point's tones were played in (from the CALIB's plan or the
  // dataset's record column); empty: every tone played alone. Linear (describing-function)
  // evaluation solves the tones of a record together (models::ComputeTtfrf).
  std::vector<models::ToneRecord> records;
};

// Where a fit's evaluation time went, in seconds of the threads that ran the point
// evaluations (wall-clock time per thread, waits for a core included), summed
// (FitResult::times; fit.json "evaluation_times_s" and "virtual_test_counts").
struct EvaluationTimes {
  double mode_s = 0;    // the mode's evaluator (mode time: the virtual tests)
  double linear_s = 0;  // mode time: the linear model (its Jacobian, the surrogate's steps)
  // Mode time, the virtual tests' stages (estimation::PointInfo): set-up, periodic searches,
  // the records read from their orbits, the settle path's integrations (settle + record), the
  // lab's processing.
  double setup_s = 0, search_s = 0, orbit_s = 0, settle_run_s = 0, processing_s = 0;
  // ... and their counts: records started at their periodic state, the periods the searches
  // integrated, records that took the settle path.
  long periodic_records = 0, periods = 0, settled_records = 0;
  EvaluationTimes& operator+=(const EvaluationTimes& o);
};

// Evaluation of one operating point for a parameter vector (SI, the model's full vector): the
// model's TTFRF (magnitude, phase) at exactly point.frequency_Hz. Thread-safe. `from` (optional)
// starts the evaluation from the state a nearby one solved, `solved` (optional) receives this
// one's (the linear evaluator's multi-tone balances, models::MultiToneState; a finite-
// difference column starts from its base point's); the time evaluator ignores both.
class PointEvaluator {
 public:
  virtual ~PointEvaluator() = default;
  // `stages` (optional): the evaluator adds the stages of this evaluation it can tell apart
  // (the time evaluator: EvaluationTimes' virtual-test stages).
  virtual models::Ttfrf Evaluate(const models::Model& model, const std::vector<double>& params_si, const PointData& point,
                                 const models::MultiToneState* from = nullptr,
                                 models::MultiToneState* solved = nullptr, EvaluationTimes* stages = nullptr) const = 0;
};
// Linear: Assembly + ComputeTtfrf (describing-function friction).
std::unique_ptr<PointEvaluator> MakeLinearEvaluator();
// Time: the CVODE virtual test (estimation::SimulateDatasetPoint) of the plan point mapped to
// each data point, reduced to the records that play a tone of the point's fitted tones (records
// are independent simulations, so this is exact); the dataset's tones are picked from the
// simulated point. One thread per call (the Problem runs points in parallel).
std::unique_ptr<PointEvaluator> MakeTimeEvaluator(const signal::TestPlan& plan, const std::vector<PointData>& points, bool periodic,
                                                  const std::string& where);
// The plan point of a data point: label == id, else the same speed, mean torque and amplitude
// (within 1e-6 relative). Throws std::invalid_argument naming the point when none matches.
int MatchPlanPoint(const signal::TestPlan& plan, const std::string& id, double speed_rpm, double mean_torque_Nm,
                   double amplitude_Nm, const std::string& where);

struct PointModal {
  std::optional<double> fn_Hz, zeta, ar_order, ar_depth_db;
  std::optional<double> ar_zeta;                // the notch's 3 dB-up damping ratio (eq. 5.2)
  std::optional<double> cutoff_Hz, lf_gain_db;  // open converters (objective.lowpass_gain_below_Hz)
  std::string lowpass_why;                      // why they are missing (ComputeCutoff's message)
};

// The first model evaluation that failed (Problem::first_failure): where and why, so a fit that
// stops on it says "point '750rpm' (750 rpm, ...): ... did not converge at 12.4 Hz at K = ..."
// instead of only "cannot be evaluated".
struct EvaluationFailure {
  std::string point_id;
  double speed_rpm = 0;
  std::optional<double> frequency_Hz;  // the tone, when the failure names one
  std::string what;                    // the model's (or the check's) own message
  std::string parameters;              // the free parameters' values, user units ("a = 1 Nm, b = 2")
  bool linear_model = false;           // time mode: the describing-function (Jacobian) model failed
  std::string ToString() const;        // one line
};

// What one build of a joint calibration brings: its model and dataset (and a plan when not read
// from the build's plan_path), in the order of CalibConfig::builds.
struct BuildInput {
  models::Model model;
  data::Dataset dataset;
  std::optional<signal::TestPlan> plan;
};
// Loads every build's model and dataset from their paths.
std::vector<BuildInput> LoadBuilds(const CalibConfig& config);

class Problem {
 public:
  // Validates everything against the model and the dataset; throws std::invalid_argument.
  // Time mode loads config.plan_path unless `plan` is given (tests pass an inline plan).
  Problem(const CalibConfig& config, models::Model model, data::Dataset dataset,
          std::optional<signal::TestPlan> plan = std::nullopt);
  // A joint calibration (config.builds, one BuildInput each): every build is validated as a
  // problem of its own (BuildCalibConfig), then joined: one free parameter per shared path (the
  // first build that holds it gives its initial value and bounds), one per build and path for
  // per_build ones ("path@build"), the points of all builds (ids "build/id") with their
  // residuals in build order, the regularisation of a shared table once. The parameter vector
  // (FullParams) is the builds' model vectors one after another (BuildParams takes one out).
  Problem(const CalibConfig& config, std::vector<BuildInput> builds);

  const CalibConfig& config() const { return config_; }
  // The model (single-build problems; a joint problem throws std::logic_error: use build_model).
  const models::Model& model() const;
  bool joint() const { return !builds_.empty(); }
  int num_builds() const { return joint() ? static_cast<int>(builds_.size()) : 1; }
  const models::Model& build_model(int b) const;
  const CalibConfig& build_config(int b) const;  // BuildCalibConfig (single build: config())
  // Build b's model vector out of a FullParams vector.
  std::vector<double> BuildParams(const std::vector<double>& full_si, int b) const;
  // Whether the free parameter fp is a parameter of build b's model.
  bool BuildHolds(int b, const FreeParameter& fp) const;
  const std::vector<FreeParameter>& parameters() const { return params_; }
  const std::vector<PointData>& points() const { return points_; }
  int num_parameters() const { return static_cast<int>(params_.size()); }
  int num_residuals() const { return n_residuals_; }
  int num_data_residuals() const { return n_data_residuals_; }

  double ToScaled(int j, double si) const;
  double ToSi(int j, double u) const;
  double DsiDu(int j, double u) const;
  std::vector<double> InitialScaled() const;
  std::vector<double> LowerScaled() const;
  std::vector<double> UpperScaled() const;
  std::vector<double> FullParams(const double* u) const;   // the model's vector (SI)

  // All residuals at scaled u. False when the model cannot be evaluated there. `parallel`:
  // points on up to solver.threads threads (time mode; the plain path stays serial).
  // `solved` (optional): each point's solved state (PointEvaluator), to start the finite-
  // difference columns about u from.
  bool Residuals(const double* u, double* r, bool parallel = false, std::vector<models::MultiToneState>* solved = nullptr) const;
  double fd_step() const;
  // The block of point p (r points at the start of the whole residual vector). `linear`: from
  // the describing-function linear model whatever the mode (the time mode's Jacobian model).
  bool PointResiduals(const std::vector<double>& full_si, int p, double* r, bool linear = false,
                      const models::MultiToneState* from = nullptr, models::MultiToneState* solved = nullptr) const;
  // The same block from a model TTFRF of point p already computed (at exactly its tones).
  bool PointResidualsFrom(const models::Ttfrf& t, int p, double* r) const;
  // Every residual from the describing-function linear model, whatever the mode.
  bool LinearResiduals(const double* u, double* r) const;
  // Prior, smoothness and ordering (monotone, at_most) residuals.
  void RegularizationResiduals(const double* u, double* r) const;
  int regularization_offset() const { return n_data_residuals_; }

  // Model TTFRF and modal metrics at one point.
  models::Ttfrf ModelTtfrf(const std::vector<double>& full_si, int p, bool linear = false,
                           const models::MultiToneState* from = nullptr, models::MultiToneState* solved = nullptr) const;
  PointModal ModalOf(const PointData& pt, std::span<const double> magnitude) const;

  long evaluations() const { return evaluations_.load(); }                // of the mode's evaluator
  long linear_evaluations() const { return linear_evaluations_.load(); }  // time mode: Jacobian model
  EvaluationTimes evaluation_times() const;                              // since reset_evaluations()
  void reset_evaluations() const;

  // Failed point evaluations (a model exception, or a non-positive / non-finite TTFRF magnitude)
  // since clear_failures(), and the first of them. Thread-safe; RunFit clears them per start.
  long failed_evaluations() const { return failed_evaluations_.load(); }
  std::optional<EvaluationFailure> first_failure() const;
  // What the user should know about the problem as set up (e.g. a nonlinear model evaluated
  // without the test's tone grouping); copied into FitResult::warnings.
  const std::vector<std::string>& warnings() const { return warnings_; }
  void clear_failures() const;
  // Records a failure at point p with the model vector full_si (kept if it is the first).
  void RecordFailure(int p, const std::vector<double>& full_si, const std::string& what,
                     std::optional<double> frequency_Hz = std::nullopt, bool linear = false) const;

 private:
  CalibConfig config_;
  models::Model model_;
  std::vector<FreeParameter> params_;
  std::vector<PointData> points_;
  struct TableGroup {                 // a fitted table's free knots and their regularisation
    std::vector<int> knots;           // indices into params_
    double scale = 1;                 // the table's largest knot
    double smoothness = 0;
    bool monotone = false;
  };
  std::vector<TableGroup> table_groups_;
  struct KnotOrder {                  // params_[lower_knot] <= params_[upper_knot] (at_most), penalised
    int lower_knot = 0, upper_knot = 0;
    double scale = 1;
  };
  std::vector<KnotOrder> knot_orders_;
  std::unique_ptr<PointEvaluator> evaluator_, linear_evaluator_;
  struct Build {                      // joint: one build's model, evaluators and place in FullParams
    CalibConfig config;
    models::Model model;
    std::unique_ptr<PointEvaluator> evaluator, linear_evaluator;
    int offset = 0;                   // of its model vector in FullParams
  };
  std::vector<Build> builds_;
  int n_residuals_ = 0, n_data_residuals_ = 0;
  void ApplyInitialValues();          // initial_from, then initial_si; then the scales
  // The model must evaluate at the initial values (linear mode; time mode with jacobian: linear,
  // its describing-function model); throws as the constructor documents.
  void CheckInitialValuesEvaluate() const;
  const ObjectiveConfig& ObjectiveOf(const PointData& pt) const;  // its build's (joint) or the CALIB's
  void LayOutRegularization();        // n_residuals_ from n_data_residuals_ and the penalties
  std::vector<std::string> warnings_;
  mutable std::atomic<long> evaluations_{0}, linear_evaluations_{0};
  mutable std::mutex times_mutex_;
  mutable EvaluationTimes times_;
  mutable std::atomic<long> failed_evaluations_{0};
  mutable std::mutex failure_mutex_;
  mutable std::optional<EvaluationFailure> first_failure_;
};

// Why a fit (or one start of it) ended, in the spirit of ceres::TerminationType. Its name
// (TerminationName) is fit.json's "termination".
enum class Termination {
  kConverged,           // CONVERGED: the solver's convergence test passed
  kIterationLimit,      // ITERATION_LIMIT: max_iterations (LM) or surrogate steps reached
  kCostFunctionFailed,  // COST_FUNCTION_FAILED: the model could not be evaluated where the solver needed it
  kNoProgress,          // NO_PROGRESS: the solver stopped short of convergence without a step that lowers the cost
  kUserInterrupt,       // USER_INTERRUPT: FitObserver::ShouldStop() asked to stop (e.g. SIGINT)
  kBadStart,            // BAD_START: the model cannot be evaluated at the start values
  kSolverFailure,       // SOLVER_FAILURE: any other failure of the solver (the message says which)
};
const char* TerminationName(Termination t);

// What ended a fit, like ceres::Solver::Summary: the termination, one line saying why (with the
// first failed model evaluation and its place when one matters), the global search's NLopt result.
struct FitSummary {
  Termination termination = Termination::kSolverFailure;
  std::string message;                  // one line
  long failed_evaluations = 0;          // point evaluations that failed during the fit (all starts)
  std::optional<std::string> first_failure;  // EvaluationFailure::ToString() of the first of them
  std::string nlopt_result;             // global search: NLopt's result ("NLOPT_MAXEVAL_REACHED"); "" = none
  std::optional<double> nlopt_cost;     // the global search's best cost
  bool converged() const { return termination == Termination::kConverged; }
  std::string BriefReport() const;      // "CONVERGED: ..." (one line)
};

// Receives what a fit reports while it runs (Fit, RunFit). Every method has a default that does
// nothing. OnProgress and OnLinearStageDone are called on the thread that called Fit/RunFit;
// ShouldStop may be called from any thread the fit uses (solver.threads), so it must be
// thread-safe and cheap (an atomic flag). An exception thrown by OnLinearStageDone ends Fit and
// propagates to its caller; OnProgress and ShouldStop must not throw.
class FitObserver {
 public:
  virtual ~FitObserver() = default;
  // One progress line without the newline ("fit: start 1/3  iteration   4  cost 1.234e-02"),
  // only when the CALIB's solver.progress is true.
  virtual void OnProgress(const std::string& line) { (void)line; }
  // The linear stage of a polished fit is done; the time-domain polish starts when this returns.
  virtual void OnLinearStageDone(const Problem& problem, const FitResult& result) {
    (void)problem, (void)result;
  }
  // True asks the fit to stop at the next iteration (or evaluation); the result then holds the
  // best point so far and Termination::kUserInterrupt.
  virtual bool ShouldStop() { return false; }
};

struct StartResult {
  std::vector<double> start_si, value_si;
  double cost = 0;
  bool converged = false;
  Termination termination = Termination::kSolverFailure;
  int iterations = 0;
  std::string message;                      // the solver's message (with the first failure's place)
};

struct ModalRow {
  std::string id;
  double speed_rpm = 0;
  std::optional<double> fn_test_Hz, fn_model_Hz, zeta_test, zeta_model, fn_error_pct, zeta_error_pct;
  bool fn_pass = false, zeta_pass = false;
};

struct FitResult {
  std::vector<double> value_si, std_error_si;
  Eigen::MatrixXd correlation;
  std::vector<double> singular_values;      // of the scaled Jacobian, descending
  std::vector<std::string> warnings;        // identifiability
  double cost = 0;                          // 0.5 * sum r^2
  double rss = 0;                           // data residuals only
  bool converged = false;
  std::string termination;                  // the best start's solver message (summary.message: the fit's)
  FitSummary summary;                       // termination, one-line message, NLopt result
  std::vector<StartResult> starts;
  int best_start = 0;
  int n = 0, k = 0;
  double aic = 0, bic = 0;
  double rms_error_db = 0;
  std::vector<double> rms_error_db_per_point;
  std::vector<ModalRow> modal;
  long evaluations = 0;
  long linear_evaluations = 0;              // time mode with jacobian: linear
  EvaluationTimes times;                    // thread seconds of the evaluations, by stage
  double wall_s = 0;
  std::vector<double> full_params_si;       // the model vector at the optimum
  // The model TTFRF of every point at the optimum (the mode's evaluator), as the statistics
  // computed it; nullopt where the point could not be evaluated.
  std::vector<std::optional<models::Ttfrf>> model_ttfrf;
};

// Runs the starts of one problem (NLopt global search and/or Latin-hypercube multistart, LM or
// surrogate steps per start), then the statistics at the best start. Never throws for a solver
// failure: it is in result.summary. `observer` (optional) receives progress lines and may stop
// the fit. Prefer Fit() (fit.hpp), which also checks and runs a configured polish.
FitResult RunFit(const Problem& problem, FitObserver* observer = nullptr);
// The polish's configuration: `config` in mode time from `result`'s fitted values, with the
// polish's bands, Jacobian and iterations, one LM start. In a joint calibration the polish's bands
// and objective (when given) are every build's.
CalibConfig PolishCalibConfig(const CalibConfig& config, const Problem& fitted, const FitResult& result);
// The fitted problem's model with every parameter at `result`'s optimum (held parameters of a
// polish keep the linear fit's values). A joint problem has one per build: FittedBuildModel.
models::Model FittedModel(const Problem& fitted, const FitResult& result);
models::Model FittedBuildModel(const Problem& fitted, const FitResult& result, int b);

// Deterministic Latin hypercube in [lo, hi]^d (n samples) from std::mt19937_64(seed).
std::vector<std::vector<double>> LatinHypercube(int n, const std::vector<double>& lo, const std::vector<double>& hi,
                                                std::uint64_t seed);

// The model file's own text with every value that differs from it (the fitted ones, and a
// polish's held ones) spliced in, in the units written there, under a "# Fitted by" line
// (models::WriteParameterValues: comments and layout kept, reload checked). Throws
// std::runtime_error naming a parameter the file has no place for (derived), or when the file
// no longer matches the problem's model. `written_to`: where the text will be stored (a variant's
// `base:` is rewritten to reach its base from there).
std::string FittedModelYaml(const Problem& problem, const std::vector<double>& full_params_si,
                            const std::string& written_to = "");
// The same for build b of a joint problem (full_params_si: the joint vector); for b = 0 of a
// single-build problem the same as FittedModelYaml.
std::string FittedBuildModelYaml(const Problem& problem, int b, const std::vector<double>& full_params_si,
                                 const std::string& written_to = "");
// The text fitted_model.yaml is made from: config.model_text, else the file model_path (nullopt
// when it cannot be read).
std::optional<std::string> ModelFileText(const CalibConfig& config);
// What a fitted value's reader should know (fit.json "flags", the report, batch tables):
// "at bound" (within 1e-6 of the range of a bound: the optimum may lie beyond it), "poorly
// identified" (standard error above half the value's magnitude, or none).
std::vector<std::string> ParameterFlags(double value, double std_error, double lower, double upper);
std::string FitJson(const Problem& problem, const FitResult& result,
                    const std::pair<const Problem*, const FitResult*>& linear_stage = {nullptr, nullptr});
std::string ParametersCsv(const Problem& problem, const FitResult& result);
std::string ModalErrorsCsv(const Problem& problem, const FitResult& result);
std::string FormatSummary(const Problem& problem, const FitResult& result);
// The fit for MATLAB (docs/calibration_format.md "fit.mat"): a MATLAB v7.3 file of plain
// variables (texts as char rows, numbers as columns): the parameters in the user's units and SI
// with standard errors, bounds and correlations, the modal table, and the TTFRFs, test and model
// (result.model_ttfrf, the statistics' evaluation at the optimum), one row per point and tone.
// Written to `file`; `name` in messages.
void WriteFitMat(const std::string& file, const Problem& problem, const FitResult& result, const std::string& name);
// Writes DIR/fit.json, fit.mat, parameters.csv, modal_errors.csv, fitted_model.yaml atomically.
// With a polish, `linear_stage` is the linear fit it started from (fit.json "linear_fit").
void WriteFitOutputs(const std::string& dir, const Problem& problem, const FitResult& result,
                     const std::pair<const Problem*, const FitResult*>& linear_stage = {nullptr, nullptr});

}  // namespace ttfit::calibration
