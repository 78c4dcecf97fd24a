// Where a model fails against the measurements of a calibration setup (docs/compare.md):
//   Compare         - the model (a full parameter vector, SI) against the Problem's point data:
//                     per tone residuals (dB, deg) and their standard deviations from the
//                     coherence (H1 variance), per point rms, fn, zeta, peak level and
//                     anti-resonance of test and model with standard errors, pass/fail against
//                     the CALIB's targets, trends of the feature errors over speed, flags of what
//                     is not the model's fault (imbalance lines, low coherence, modes at a band
//                     edge) and of values far from their prior, the worst frequency regions;
//   CompareJson / ResidualsCsv / FormatCompareSummary / WriteCompareOutputs - compare.json,
//                     residuals.csv and the ten-second terminal summary.
// The same point data, tones, bands, tracked mode and modal metrics as the fit (the
// calibration::Problem built from the CALIB). Prints nothing.
#pragma once

#include "estimation/calibration/calibration.hpp"
#include "estimation/diagnosis/cpa_damping.hpp"

#include <optional>
#include <string>
#include <vector>

namespace ttfit::diagnosis {

// Coherence below this is "low" (tone flags, low_coherence_tones per point).
inline constexpr double kLowCoherence = 0.8;
// An engine-order tone is an imbalance line when its coherence is low (< kLowCoherence) or low
// for its point: its magnitude sigma above this multiple of the point's median tone sigma.
inline constexpr double kImbalanceSigmaRatio = 3.0;
// A trend is significant when |t| > kTrendT over at least kTrendMinPoints points.
inline constexpr double kTrendT = 2.0;
inline constexpr int kTrendMinPoints = 3;
// A mode is flagged when its fn lies within this fraction of a band edge.
inline constexpr double kBandEdgeFraction = 0.05;
// Value flags: farther than this many prior sigmas, or beyond this factor of the stated initial.
inline constexpr double kPriorSigmas = 3.0;
inline constexpr double kInitialFactor = 5.0;

// How the lab's FRF was averaged, for the H1 variance: n_d blocks per record and the frequency
// bin (for "within one bin of an engine order").
struct CompareOptions {
  int averages = 3;                   // n_d
  std::string averages_source = "default: three half-overlapping blocks per record (the lab's record = 2/df)";
  std::optional<double> bin_Hz;       // nullopt: the smallest tone spacing of each point
  std::string bin_source = "the smallest tone spacing of each point";
};

// n_d and the bin from the CALIB's plan (`plan:`, the dataset's own test plan: its record
// length, df and overlap through signal::ComputeSegmentation) when it names one, else the
// defaults above. Throws std::invalid_argument for a plan that does not load.
CompareOptions CompareOptionsFor(const calibration::CalibConfig& config);

// Standard deviations of one H1 estimate from n_d averages at coherence gamma2 (Bendat &
// Piersol, Random Data, 4th ed., Table 9.6): relative magnitude error and phase error (rad)
// are both sqrt((1 - gamma2) / (2 n_d gamma2)). Infinite at gamma2 = 0, 0 at gamma2 = 1.
struct ToneSigma {
  double relative = 0;                // std of |H| / |H|
  double db = 0;                      // 20/ln(10) x relative
  double phase_deg = 0;               // relative (rad) in degrees
};
ToneSigma H1Sigma(double gamma2, int averages);

struct ToneComparison {
  double frequency_Hz = 0;
  double measured_db = 0, model_db = 0, residual_db = 0;       // residual = model - measured
  std::optional<double> measured_phase_deg, model_phase_deg;
  std::optional<double> residual_phase_deg;                     // wrapped to [-180, 180)
  std::optional<double> coherence;                              // gamma^2; nullopt: the dataset has none
  std::optional<double> sigma_db, sigma_phase_deg;              // nullopt without coherence (or gamma^2 = 0)
  std::optional<double> residual_sigmas, phase_residual_sigmas; // nullopt when the sigma is 0 or absent
  bool low_coherence = false;                                   // gamma^2 < kLowCoherence
  int engine_order = 0;                                         // 1 or 2: within one bin of k x speed/60
};

// A feature of test and model: the error is model vs test (relative in % for fn, zeta and
// tuning order; a difference in dB for levels); the test's std error from the tones' sigmas
// (a seeded parametric bootstrap of 200 draws, docs/compare.md), the error's from the test's.
struct Feature {
  std::optional<double> test, model, error;
  std::optional<double> test_std_error, error_std_error;
};

// A mode of objective.track at one point: fn (error %), zeta (%), peak level (dB) of the
// half-power estimate about where the data's tracked peak lies.
struct TrackedModeComparison {
  std::string name;
  std::optional<modal::FrequencyBand> band;  // where the data's mode was tracked to (nullopt: not found)
  Feature fn_Hz, zeta, peak_db;
};

struct PointComparison {
  std::string id;
  double speed_rpm = 0;
  std::vector<ToneComparison> tones;
  double rms_db = 0;                   // over the point's tones (the fit's rms_error_db)
  std::optional<double> rms_sigmas;    // rms of residual_sigmas over the tones that have one
  Feature fn_Hz, zeta, peak_db;        // errors: fn %, zeta %, peak dB
  std::vector<TrackedModeComparison> modes;  // objective.track's, in its order
  Feature ar_order, ar_depth_db;       // with an antiresonance_band: order %, depth dB,
  Feature ar_zeta;                     // the notch's 3 dB-up zeta (eq. 5.2) %
  std::vector<CpaDampingEstimate> cpa_damping;  // eq. 5.7 per active CPA (estimation/diagnosis/cpa_damping.hpp)
  Feature cutoff_Hz, lf_gain_db;       // with objective.lowpass_gain_below: cut-off %, 0 Hz gain dB
  Feature speed_ratio;                 // an open converter: the model's steady-state SR against the
                                       // dataset's (speed_ratio, or output / input speed), %
  std::optional<bool> fn_pass, zeta_pass;      // nullopt when the error is not available
  int low_coherence_tones = 0;
};

enum class TrendAxis { Speed, SpeedRatio };  // over the output speed, or an open converter's SR

struct Trend {
  std::string feature;                 // "fn_error_pct", "zeta_error_pct", "peak_error_db", "cutoff_error_pct",
                                       // "lf_gain_error_db", "speed_ratio_error_pct", "rms_db"
  std::string unit;                    // "%" or "dB"
  std::string axis = "speed_rpm";      // "speed_rpm" | "speed_ratio"
  int points = 0;
  double intercept = 0;                // error at 0 rpm (at SR 0)
  double slope = 0;                    // per 1000 rpm (per 0.1 SR)
  std::optional<double> slope_std_error;  // the same; nullopt with fewer than 3 points
  std::optional<double> t;             // slope / std error (+-inf when the std error is 0)
  std::string classification;          // "constant" | "rising" | "falling"
  double x_lo = 0, x_hi = 0;           // the lowest and highest speed (rpm) or SR
  double value_lo = 0, value_hi = 0;   // the line there
  std::string sentence;
};

struct Flag {
  std::string kind;                    // imbalance_line | low_coherence | mode_at_band_edge |
                                       // far_from_prior | far_from_initial | cpa_damping_unavailable |
                                       // cutoff_unavailable
  std::string point;                   // "" for parameter flags
  std::optional<double> frequency_Hz;
  std::string parameter;               // parameter flags
  std::string sentence;
};

struct Region {
  std::string point;
  double speed_rpm = 0;
  double f_lo_Hz = 0, f_hi_Hz = 0;
  int tones = 0;
  double mean_residual_db = 0;
  std::optional<double> mean_residual_sigmas;
  double score = 0;                    // sum of squared residuals in sigmas (in dB without sigmas)
};

struct ParameterValue {
  std::string name, unit;              // unit: the CALIB's user unit ("" = SI)
  double value_si = 0, value = 0;
  std::optional<double> prior_mean, prior_sigma, initial;  // user units
};

struct Comparison {
  std::string calib, model, dataset;
  std::string mode;                    // "linear" | "time"
  bool has_coherence = false;          // every point has coherence
  int averages = 3;
  std::string averages_source, bin_source;
  calibration::Targets targets;
  std::vector<modal::FrequencyBand> bands;
  std::optional<modal::FrequencyBand> mode_band, antiresonance_band;
  bool antiresonance_in_orders = false;  // antiresonance_band is in orders (objective.antiresonance_orders)
  std::optional<double> lowpass_gain_below_Hz;  // the low-pass features are computed
  std::vector<calibration::ObjectiveConfig::TrackedBand> track;  // objective.track's modes
  std::vector<ParameterValue> parameters;  // the CALIB's free parameters at the compared values
  std::vector<PointComparison> points;
  double rms_db = 0;
  std::optional<double> rms_sigmas;
  std::vector<Trend> trends;           // over speed
  std::vector<Trend> sr_trends;        // over the model's SR, when every point has one
  std::vector<Flag> flags;
  std::vector<Region> worst_regions;   // at most 3, worst first
};

// Compares the model at `full_params_si` (the problem model's whole vector) with the problem's
// data. `calib` holds the free parameters whose priors and initials are checked (default:
// `problem` itself; a problem built from another model passes the CALIB's own problem, values
// are then found by name). Throws std::runtime_error naming the point when the model cannot be
// evaluated.
Comparison Compare(const calibration::Problem& problem, const std::vector<double>& full_params_si,
                   const CompareOptions& options = {}, const calibration::Problem* calib = nullptr);

// The least-squares line y = a + b x (x in rpm; with TrendAxis::SpeedRatio the SR, slope per
// 0.1 SR) with the trend rule (docs/compare.md). `y_std` (optional, one per point) are standard
// errors of the values: the slope's std error is the larger of the scatter's and the one
// propagated from them.
Trend FitTrend(const std::string& feature, const std::string& unit, const std::vector<double>& x,
               const std::vector<double>& y, const std::vector<std::optional<double>>& y_std = {},
               TrendAxis axis = TrendAxis::Speed);

// Build b of a joint calibration (CALIB builds:) at full_params_si, the joint problem's vector
// (its start, or a fit's optimum): that build's own problem (its data, points, bands and
// objective) compared at its slice of the vector, as `ttfit compare` of the build alone would.
// `ttfit fit` and `ttfit compare` write it to DIR/builds/NAME/.
Comparison CompareBuild(const calibration::Problem& joint, const std::vector<double>& full_params_si, int b);

// The comparisons `ttfit compare` makes (docs/compare.md), from files:
//   CompareFiles(CALIB)                the CALIB's model at its start values (nothing fitted);
//   CompareFiles(CALIB, "", MODEL)     MODEL (e.g. a fit's fitted_model.yaml) against the
//                                      CALIB's data, points, bands and objective;
//   CompareFiles(MODEL, DATA)          MODEL against every point and tone of DATA (no CALIB).
// `config` receives the setup used (its model, dataset and plan paths: the inputs). Bad input
// throws std::invalid_argument with one line naming the file.
Comparison CompareFiles(const std::string& first, const std::string& dataset = "", const std::string& model = "",
                        calibration::CalibConfig* config = nullptr);
// The checks of CompareFiles' arguments that need no file read (the forms, a dataset's extension,
// no truth file as the model): std::invalid_argument. CompareFiles makes them first; the CLI too,
// before it takes its output folder.
void CheckCompareArguments(const std::string& first, const std::string& dataset, const std::string& model);

std::string CompareJson(const Comparison& c);
std::string ResidualsCsv(const Comparison& c);
std::string FormatCompareSummary(const Comparison& c);
// DIR/compare.json and DIR/residuals.csv, each written atomically.
void WriteCompareOutputs(const std::string& dir, const Comparison& c);

}  // namespace ttfit::diagnosis
