// Design tuning of a model (docs/tune_format.md): free design parameters chosen within bounds so
// that the model's TTFRF meets a target over a set of operating points:
//   peak    minimise the largest TTFRF magnitude over a band (minimax: the equal-peak criterion of
//           a tuned absorber),
//   rms     minimise the rms TTFRF magnitude over a band,
//   orders  minimise the largest TTFRF magnitude at given orders of each point's speed (e.g. a
//           CPA's notch kept on the firing order across a speed range);
// subject to constraints (every oscillatory mode's fn outside a band, a ratio of two parameters
// within limits). Amplitude-dependent elements are linearised by their describing function at
// each point's dynamic torque, as `ttfit frf` does.
//
// Solved in scaled coordinates (each parameter mapped to [0, 1], linearly or logarithmically):
// an optional NLopt global search on the objective with a penalty for violated constraints, then
// local NLopt SLSQP (or COBYLA) runs from the initial values, the global search's best point and
// Latin-hypercube starts. The minimax objectives are solved in epigraph form: minimise t subject
// to every local maximum of the magnitude (each a smooth function of the parameters: its
// gradient is the magnitude's gradient at the peak's frequency) lying at or below t, so the
// optimum's peaks come out equal to the solver's tolerance rather than to a grid's spacing.
// Peaks are located on a grid of `resolution` frequencies over the band and refined by golden
// section to 1e-9 relative in frequency.
//
// Bad input throws std::invalid_argument with one line naming the TUNE file, line and key,
// before anything is solved; a model that cannot be evaluated at the start throws
// models::ComputationError naming the point.
#pragma once

#include "estimation/modal/modal.hpp"
#include "models/model_loader.hpp"
#include "models/units.hpp"

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace ttfit::tune {

enum class Scale { Linear, Log };

constexpr double kFeasible = 1e-6;   // a constraint value at or below this holds

// The frequency (Hz) of an engine order at a speed (rpm).
inline double OrderFrequency(double order, double speed_rpm) { return order * speed_rpm / 60.0; }
enum class ObjectiveKind { Peak, Rms, Orders };
enum class GlobalAlgorithm { None, Direct, Crs2, Isres };
enum class LocalAlgorithm { Slsqp, Cobyla };
const char* ToString(ObjectiveKind k);    // "peak" | "rms" | "orders"
const char* ToString(GlobalAlgorithm g);  // "none" | "direct" | "crs2" | "isres"
const char* ToString(LocalAlgorithm l);   // "slsqp" | "cobyla"

// A design parameter: a model path with bounds and its manufacturing tolerance, all resolved
// to SI against the model when the TUNE is loaded.
struct DesignParameter {
  std::string path;
  int index = 0;                     // in the model's ParameterSet
  models::Quantity quantity = models::Quantity::Dimensionless;
  std::string unit;                  // the user's unit for reports (the bounds' unit)
  double initial_si = 0, lower_si = 0, upper_si = 0;
  Scale scale = Scale::Linear;
  // tolerance: relative (0.05 = +-5 %) or absolute (SI); default +-5 %
  double tolerance = 0.05;
  bool tolerance_relative = true;
  std::string where;                 // "tune.yaml:7: parameters[0]"
};

struct TunePoint {
  std::string label;                 // "1500rpm" unless given
  double speed_rpm = 0, mean_torque_Nm = 0, amplitude_Nm = 1;
  bool clutch_open = false;
  std::string where;
};

struct Constraint {
  enum class Kind { ModeOutside, Ratio };
  Kind kind = Kind::ModeOutside;
  // ModeOutside: every oscillatory mode with zeta below max_zeta lies outside [lo, hi] Hz at
  // every point
  modal::FrequencyBand band;
  double max_zeta = 0.5;
  // Ratio: min <= value(numerator) / value(denominator) <= max (either bound optional)
  std::string numerator, denominator;
  int numerator_index = -1, denominator_index = -1;
  std::optional<double> min, max;
  std::string text;                  // "mode outside [20, 35] Hz", "a / b in [0.5, 2]"
  std::string where;
};

struct SolverSettings {
  GlobalAlgorithm global = GlobalAlgorithm::Direct;
  int global_evaluations = 300;
  LocalAlgorithm local = LocalAlgorithm::Slsqp;
  int multistart = 3;                // local runs: initial values, global best, then hypercube
  std::uint64_t seed = 1;
  int max_evaluations = 400;         // per local run (objective and constraint evaluations)
  double xtol = 1e-9;                // relative, in scaled coordinates
  bool progress = true;
};

struct TuneConfig {
  std::string source;                // the TUNE file (messages)
  std::string model_path;            // resolved against the TUNE file's folder
  std::vector<DesignParameter> parameters;
  std::vector<TunePoint> points;
  ObjectiveKind objective = ObjectiveKind::Peak;
  std::optional<modal::FrequencyBand> band;   // peak, rms (required there)
  std::vector<double> orders;                  // orders (required there)
  int resolution = 400;
  std::vector<Constraint> constraints;
  SolverSettings solver;
  // confirm: {plan: PLAN.yaml}: the initial and the tuned design measured in the virtual test
  // of this plan (CVODE, the lab's processing), the objective taken over the plan's tones
  std::string confirm_plan;          // resolved against the TUNE file's folder; "" = none
};

// Loads and validates a TUNE file against its model (paths, units, bounds, tolerances,
// constraints); the model it names is loaded into `model` when given.
TuneConfig LoadTuneConfig(const std::string& path, models::Model* model = nullptr);
TuneConfig ParseTuneConfig(const std::string& yaml_text, const std::string& source, const std::string& base_dir,
                           models::Model* model = nullptr);

struct Peak {
  double frequency_Hz = 0;
  double db = 0;                     // 20 log10 |TTFRF|
  bool at_band_edge = false;
};

// The objective at one operating point.
struct PointValue {
  double db = 0;                     // peak: the largest peak; rms: the rms over the band;
                                     // orders: the largest magnitude at the orders
  double frequency_Hz = 0;           // where the largest value sits (rms: 0)
  std::vector<Peak> peaks;           // peak: every local maximum in the band, by frequency;
                                     // orders: one per order (frequency = order x speed)
};

struct Evaluation {
  double objective_db = 0;           // max (peak, orders) or overall rms (rms) over the points
  std::vector<PointValue> points;
  std::vector<double> constraints;   // one per Constraint: <= 0 holds (scaled, see docs)
  double max_violation = 0;          // largest positive constraint value (0 when all hold)
};

// Evaluates a design (SI values of the design parameters, in config order).
class Tuner {
 public:
  Tuner(TuneConfig config, models::Model model);
  const TuneConfig& config() const { return config_; }
  const models::Model& model() const { return model_; }
  int num_parameters() const { return static_cast<int>(config_.parameters.size()); }

  std::vector<double> Initial() const;
  // The design (SI) at scaled coordinates u (each clamped to [0, 1]).
  std::vector<double> FromScaled(const std::vector<double>& u) const;
  // The frequencies the objective reads at point p: the band's grid, or the orders' frequencies.
  std::vector<double> ObjectiveFrequencies(size_t p) const;
  // The constraint values alone (<= 0 holds), without the TTFRF's peaks.
  std::vector<double> Constraints(const std::vector<double>& design_si) const;
  Evaluation Evaluate(const std::vector<double>& design_si) const;
  // The magnitude (dB) at fixed frequencies, one list per point (the epigraph's gradients).
  std::vector<std::vector<double>> MagnitudeDb(const std::vector<double>& design_si,
                                               const std::vector<std::vector<double>>& frequencies_Hz) const;
  // The TTFRF magnitude (dB) of every point on the band's grid (peak, rms) or at the orders.
  std::vector<std::vector<double>> GridDb(const std::vector<double>& design_si) const;
  const std::vector<double>& grid_Hz() const { return grid_; }
  // The model's full parameter vector (SI) with the design applied.
  std::vector<double> FullParameters(const std::vector<double>& design_si) const;
  // The oscillatory modes (fn Hz, zeta) at point p, describing-function linearised.
  std::vector<std::pair<double, double>> Modes(const std::vector<double>& design_si, size_t p) const;

  double ToScaled(int i, double si) const;
  double FromScaled(int i, double u) const;

 private:
  TuneConfig config_;
  models::Model model_;
  std::vector<double> grid_;
};

struct RobustnessRow {
  std::string parameter;             // a path, or "all (worst corner)"
  double low_si = 0, high_si = 0;    // the values tried (the worst corner: not used)
  double objective_low_db = 0, objective_high_db = 0;
  double worst_change_db = 0;        // largest objective increase over the tuned design
  bool constraints_hold = true;      // every constraint holds at both values (every corner)
  int corner = -1;                   // the worst corner: bit i set = parameter i at its high value
  bool failed = false;               // a value could not be evaluated (worst_change_db is NaN)
  std::string note;                  // why ("" = every value could be evaluated)
};

struct StartRun {
  std::string origin;                // "initial", "global", "hypercube"
  double start_objective_db = 0, objective_db = 0, max_violation = 0;
  int evaluations = 0;
  std::string result;                // NLopt's result ("NLOPT_XTOL_REACHED")
};

// The virtual test's verdict on a tuning (TuneConfig::confirm_plan): per plan point, the
// objective over the plan's tones from the linear model (the multi-tone describing function of
// the plan's records) and from the virtual test, for the initial and the tuned design.
struct ConfirmPoint {
  std::string label;
  double speed_rpm = 0;
  double linear_initial_db = 0, linear_tuned_db = 0;
  double test_initial_db = 0, test_tuned_db = 0;
};
struct Confirmation {
  std::string plan;
  std::vector<ConfirmPoint> points;
  double linear_initial_db = 0, linear_tuned_db = 0;  // over every plan point (max or rms)
  double test_initial_db = 0, test_tuned_db = 0;
  double seconds = 0;
};

// The objective over measured tones (frequencies ascending, magnitudes linear) of a point at
// `speed_rpm`: the largest magnitude in the band (peak), the rms over the band's tones (rms),
// the largest magnitude at the orders, each taken at the tone nearest order x speed (orders).
// Throws std::invalid_argument when no tone lies in the band, or none within 1 % of an order's
// frequency.
double ToneObjectiveDb(const TuneConfig& c, double speed_rpm, const std::vector<double>& frequency_Hz,
                       const std::vector<double>& magnitude, const std::string& where);

struct TuneResult {
  std::vector<double> initial_si, tuned_si;
  Evaluation before, after;
  std::vector<RobustnessRow> robustness;
  std::optional<double> global_objective_db;  // the global search's best (penalised) objective
  std::string global_result;
  std::vector<StartRun> starts;
  int best_start = 0;
  long evaluations = 0;
  double seconds = 0;
  bool feasible = true;              // every constraint holds at the tuned design (kFeasible)
  bool interrupted = false;          // should_stop asked to stop: the best design so far (the
                                     // initial one when no local run ended), no robustness
  std::optional<Confirmation> confirmation;  // with TuneConfig::confirm_plan
};

using ProgressFn = std::function<void(const std::string&)>;

// Runs the tuning; progress lines go to `progress` when the solver asks for them; `should_stop`
// (polled at every evaluation) ends the runs early with the best design so far. Throws
// models::ComputationError when the model cannot be evaluated at the initial design.
TuneResult RunTune(const Tuner& tuner, const ProgressFn& progress = {}, const std::function<bool()>& should_stop = {});

// Outputs (docs/tune_format.md): tune.json, tuned_values.csv, points.csv, robustness.csv,
// ttfrf.csv (initial and tuned TTFRF on the grid), confirm.csv (with a confirmation), tuned_model.yaml (the model file's text with
// the tuned values spliced in, reload-checked), each written atomically into `dir`.
std::string TuneJson(const Tuner& tuner, const TuneResult& r);
std::string TunedValuesCsv(const Tuner& tuner, const TuneResult& r);
std::string PointsCsv(const Tuner& tuner, const TuneResult& r);
std::string RobustnessCsv(const Tuner& tuner, const TuneResult& r);
std::string TtfrfCsv(const Tuner& tuner, const TuneResult& r);
std::string ConfirmCsv(const TuneResult& r);  // with a confirmation
std::string TunedModelYaml(const Tuner& tuner, const TuneResult& r, const std::string& written_to = "");
std::string FormatTuneSummary(const Tuner& tuner, const TuneResult& r);
void WriteTuneOutputs(const std::string& dir, const Tuner& tuner, const TuneResult& r);

}  // namespace ttfit::tune
