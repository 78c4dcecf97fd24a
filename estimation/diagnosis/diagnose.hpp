// Diagnosis (docs/diagnosis.md): which physical effect a calibrated model is missing.
//
//   data::Dataset d = data::ReadDataset(...);
//   Stage s = LoadStage("calibrate.yaml", d, options);        // the CALIB, fitted
//   Round r = DiagnoseStage(s, d, options);                    // every candidate, fitted, ranked
//   if (r.winner >= 0) {
//     Stage next = ApplyCandidate(s, r.candidates[r.winner], d, "out", 1, options);
//     // next.calib_text / next.model_text: the files to write into "out"; next is fitted
//   }
//
// A Stage is a CALIB with its model, fitted in the linear (describing-function) mode: the
// CALIB's `polish:` is kept in its text but not run here (diagnosis compares hundreds of fits;
// `ttfit fit` of an applied CALIB runs the polish). For every candidate of the effect catalog
// (estimation/diagnosis/effect.hpp) DiagnoseStage augments the model, frees the effect's
// parameters next to the CALIB's own, refits warm-started from the stage's optimum and scores:
// the reduction of the data residuals' sum of squares (RSS), ΔBIC = BIC(candidate) - BIC(stage)
// (BIC = n ln(RSS/n) + k ln n over the data residuals: the added parameters are penalised), the
// fitted effect against its declared range (a value on a bound, e.g. a damping fitted to zero,
// is not plausible), and where the improvement lands (rms dB, fn and ζ errors per point).
// Candidates are ranked by ΔBIC, plausible ones first; the winner is the first plausible one
// with ΔBIC < -threshold that lowers the RSS by min_gain and, when the CALIB has a plan, is
// confirmed in the virtual test (DiagnoseOptions::confirm); else "no missing effect found". The
// winner is then scored by how well it predicts each test speed it was not fitted on
// (leave-one-speed-out, loso.hpp), against the calibrated model.
// When the runner-up explains the residual about as well, the round
// says so and which measurement separates the two, from the two fitted models' predictions.
//
// Thread safety: the functions may run concurrently on different stages; each candidate fit is
// independent (DiagnoseOptions::jobs of them at a time, one solver thread each).
#pragma once

#include "estimation/calibration/fit.hpp"
#include "estimation/diagnosis/effect.hpp"
#include "estimation/diagnosis/loso.hpp"

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace ttfit::diagnosis {

struct DiagnoseOptions {
  int jobs = 2;                  // candidate fits at a time
  int multistart = 1;            // starts per candidate fit: the first is the calibrated optimum
                                 // with the effect at its start value (the CALIB's own count
                                 // is kept for the stage fits)
  double threshold = 10;         // a winner must lower the BIC by more than this
  double min_gain = 0.10;        // ... and the cost by at least this fraction: below it, a gain
                                 // is within what the describing function's own bias and
                                 // correlated residuals give any extra parameter
  double absorbed_r = 0.95;      // |correlation| of an effect parameter with a CALIB one above
                                 // which the effect is also fitted with that one held at its
                                 // start value (did the CALIB parameter absorb the effect?)
  double simpler_share = 0.8;    // a confirmed winner is compared in the virtual test with a
                                 // runner-up of fewer free parameters that lowers the BIC at
                                 // least this share as much (the simpler one ranks first when
                                 // it fits there at least as well)
  std::vector<std::string> effects;  // restrict the catalog to these names (empty = all)
  // Confirm a winner in the virtual test of the CALIB's plan (time mode): at confirm_spread
  // tones of each point spread over its band plus the confirm_sharp where its fitted linear
  // model and the stage's differ most, its fitted model must also lower the time-domain
  // magnitude cost by at least min_gain against the stage's; else the next candidate that
  // passes is tried (at most 3). Without a plan nothing is confirmed.
  bool confirm = true;
  // Score the winner (and a runner-up about as good) by how well it predicts each test speed
  // when fitted without it, against the calibrated model (leave-one-speed-out, loso.hpp: one
  // refit per speed each). A score in the verdict, not a rule (loso.hpp says why).
  bool leave_one_speed_out = true;
  int confirm_sharp = 3;
  int confirm_spread = 9;
  std::function<void(const std::string&)> progress;  // progress lines (may be empty)
  std::function<bool()> should_stop;                  // polled between candidates (may be empty)
};

// How well one fitted model matches the data.
struct Figures {
  double cost = 0, rss = 0, bic = 0, rms_db = 0;
  int n = 0, k = 0;
  std::vector<double> rms_db_per_point;
  std::vector<calibration::ModalRow> modal;  // per point: fn, ζ test vs model
  calibration::FitSummary summary;
  // Per point, tone by tone: the fitted (tones in band) and model - measured in dB, where the
  // error is (the report's residual maps before and after an effect); empty when the fitted model
  // could not be evaluated again.
  std::vector<std::vector<double>> tone_Hz, residual_db;
};

struct Stage {
  std::string calib_text, calib_source;   // the CALIB's text and where it is (or will be written)
  calibration::CalibConfig config;        // parsed from calib_text
  std::string model_text, model_source;   // the model, the fitted values spliced in
  models::Model model;                    // loaded from model_text
  std::vector<std::string> point_ids;
  std::vector<double> speeds_rpm;         // per point
  bool multi_tone = false;                // some point's records play several tones
  Figures figures;
  std::vector<std::pair<std::string, double>> fitted_si;  // free parameters at the optimum
  std::vector<double> std_error_si;       // of fitted_si
  // of fitted_si: the free parameters (units, priors, table speeds); their initial_si is the
  // first CALIB's start (nominal) value, also after --apply (the applied model holds fitted values)
  std::vector<calibration::FreeParameter> parameters;
  // Suspicious fitted values: far from their prior or from their CALIB initial value.
  std::vector<std::string> suspicious;    // one sentence each
  std::string effect;                     // what was added to reach this stage ("" = the CALIB)
};

// One value of a fitted effect, in the user's unit.
struct EffectValue {
  std::string path;                       // "damping_damper.damping", "damper_fric.torque[2]"
  double value_si = 0, std_error_si = 0;  // std_error NaN when unidentified
  double baseline_si = 0;                 // the value that means "no effect"
  std::optional<double> knot_rpm;         // a table knot's speed
  std::string unit;
  models::Quantity quantity = models::Quantity::Dimensionless;
  bool on_bound = false;
  std::string Text() const;               // "0.049 ± 0.002 Nm/rpm", "+0.014 kg m^2 (0.274)"
};

struct Scored {
  Candidate candidate;
  bool evaluated = false;                 // the fit ran (else `failure` says why)
  std::string failure;
  Figures figures;
  double delta_bic = 0;                   // BIC(candidate) - BIC(stage)
  double cost_reduction = 0;              // 1 - RSS/RSS(stage), the data residuals
  std::vector<EffectValue> values;
  bool plausible = false;
  std::string implausible;                // why not, when not
  std::string sentence;                   // the finding in one sentence
  // The CALIB parameter most correlated with the effect (|r| > absorbed_r), and what the fit
  // gives with it held at its start value: "damper_loss.loss_factor (fitted 0.44, start 0.22)
  // absorbed ...: with it held ... the fit is as good".
  std::string correlated_with;
  double correlation = 0;
  std::optional<double> held_rss;         // data RSS of that fit
  std::vector<EffectValue> held_values;   // the effect's values in it
  std::vector<double> held_full_params_si;  // the augmented model's vector at its optimum
  std::string absorbed;                   // one sentence when the held fit is as good
  std::optional<double> time_cost;        // its data cost in the virtual test (confirmation)
  std::optional<double> stage_time_cost;  // the stage's at the same tones
  std::string confirmation;               // "confirmed in the virtual test ..." / "not confirmed ..."
  std::optional<LeaveOneSpeedOut> loso;   // its leave-one-speed-out prediction (the winner, an ambiguous runner-up)
  std::string loso_verdict;               // "leaving each test speed out in turn, it predicts them better ..."
  std::vector<std::pair<std::string, double>> fitted_si;  // every free parameter at the optimum
  std::vector<double> full_params_si;     // the augmented model's vector at the optimum
  std::shared_ptr<const calibration::Problem> problem;     // the candidate's fitted problem
  double seconds = 0;
};

struct Round {
  std::vector<Scored> candidates;         // ranked: plausible by ΔBIC, then the rest
  int winner = -1;                        // index into candidates; -1 = no missing effect found
  std::string verdict;                    // one sentence
  std::optional<std::string> ambiguity;   // "viscous_damping and coulomb_friction ... a test at ..."
  int evaluated = 0;
  std::vector<std::string> skipped;       // effects that could not be enumerated, and places an
                                          // effect could not patch, with why
  std::optional<LeaveOneSpeedOut> stage_loso;  // the calibrated model's, when a candidate was scored
  double seconds = 0, confirm_seconds = 0;     // confirm_seconds: leave-one-speed-out and virtual tests
  double loso_seconds = 0;
};

// Reads the CALIB and its model, fits them (linear, no polish). Throws as calibration::Fit
// (std::invalid_argument for bad input) and std::runtime_error when the fit does not converge
// at all (BAD_START, COST_FUNCTION_FAILED): a diagnosis needs a calibrated model.
Stage LoadStage(const std::string& calib_path, const data::Dataset& dataset, const DiagnoseOptions& options);
// The same from texts (calib_source names the CALIB, its folder resolves relative paths).
Stage FitStage(const std::string& calib_text, const std::string& calib_source, const std::string& model_text,
               const std::string& model_source, const data::Dataset& dataset, const DiagnoseOptions& options);

// Whether the CALIB's campaign plays several tones in one record at some point: the plan's
// records when the CALIB names a plan that loads, else the dataset's record column (two tones
// with one record number). Such records are linearised by the multiple-input describing function.
bool PlaysSeveralTonesPerRecord(const calibration::CalibConfig& config, const data::Dataset& dataset);

// Every candidate of the catalog for this stage (before fitting). An effect whose patch of the
// model text fails (an alias, a tag) is left out, with its reason in `skipped` when given; so
// is each place an effect cannot patch (EffectContext::Skip).
std::vector<Candidate> EnumerateCandidates(const Stage& stage, const DiagnoseOptions& options,
                                           std::vector<std::string>* skipped = nullptr);
// Fits and ranks every candidate.
Round DiagnoseStage(const Stage& stage, const data::Dataset& dataset, const DiagnoseOptions& options);

// The stage with candidate `c` applied: the model text with the effect and every fitted value
// (c's optimum), the CALIB text with the effect's parameters added and its paths rewritten for
// folder `dir` ("calibrate_r<round>.yaml" naming "model_r<round>.yaml"), parsed and fitted anew.
// With `hold_absorbed`, c's held variant instead: the CALIB parameter that may have absorbed the
// effect (c.correlated_with) leaves `parameters:` and keeps its start value in the model, the
// other values are the held fit's; throws std::invalid_argument when c has no held variant.
Stage ApplyCandidate(const Stage& stage, const Scored& c, const data::Dataset& dataset, const std::string& dir,
                     int round, const DiagnoseOptions& options, bool hold_absorbed = false);

// The test that tells two fitted candidates apart, from their own predictions: their linear
// TTFRFs at 0.25, 0.5, 2 and 4 times each point's dynamic torque and at 1.25 times its speed;
// the largest rms dB difference over the point's tones, against the largest at the tested
// conditions ("a test with 4x the dynamic torque (40 Nm at 2000 rpm) separates them: ...", or
// that none does when no trial differs twice as much as the tested conditions).
std::string SeparatingTest(const Scored& a, const Scored& b);

// Output files: diagnosis.json (every round, every candidate), history.json (one revision per
// stage: model file, effect added, cost, rms dB, fn/ζ errors per point), the terminal summary.
std::string DiagnosisJson(const std::vector<Stage>& stages, const std::vector<Round>& rounds);
std::string HistoryJson(const std::vector<Stage>& stages);
std::string FormatRound(const Stage& stage, const Round& round, int round_number, int show = 8);
std::string FormatStage(const Stage& stage);

}  // namespace ttfit::diagnosis
