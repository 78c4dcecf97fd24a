// The whole calibration workflow as one call (docs/calibration_format.md, "API"):
//
//   CalibConfig config = LoadCalibConfig("calibrate.yaml");
//   FitOutcome out = Fit(config, models::LoadModel(config.model_path),
//                        data::ReadDataset(config.dataset_path));
//   if (!out.summary.converged()) std::puts(out.summary.BriefReport().c_str());
//   WriteFitOutputs("fit_out", out);
//
// Fit checks every problem it will solve before solving anything (the linear fit's and, with
// `polish:`, the time-domain polish's), runs the linear fit (NLopt global search and/or
// multistart, LM with bounds), then the polish from the linear optimum when configured, and the
// statistics of each stage. Solver outcomes never throw: they are in FitOutcome::summary
// (termination, one-line message with the first failed model evaluation and its place, NLopt
// result).
#pragma once

#include "estimation/calibration/calibration.hpp"

#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace ttfit::calibration {

// Warm starts for repeated fits (diagnosis, batch): where to start and what to hold. Names are
// free parameters of the CALIB: a parameter path ("damper.stiffness"), a table knot
// ("damper_fric.torque[2]") or, in `hold`, also a whole fitted table ("damper_fric.torque").
// Takes one free parameter of a problem built from `config` out of its free set: a parameter out
// of `parameters:`, a table knot as a `fixed_knots` entry of its table (by its abscissa, in rad/s).
void HoldInConfig(CalibConfig& config, const FreeParameter& fp);

struct FitOptions {
  // Start from these values (SI) instead of the CALIB's `initial` / `initial_from`. Each must lie
  // within its bounds.
  std::vector<std::pair<std::string, double>> initial_si;
  // Hold these at their start values (initial_si if given there, else the CALIB's start): they
  // leave the free set, for the linear fit and the polish.
  std::vector<std::string> hold;
};

// What Fit returns. `problem`/`result` are the final stage (the polish when one ran);
// `linear_problem`/`linear_result` the linear stage it started from (empty without a polish).
// A FitResult's vectors follow its own Problem's parameters().
struct FitOutcome {
  std::unique_ptr<const Problem> problem;
  FitResult result;
  std::unique_ptr<const Problem> linear_problem;
  std::optional<FitResult> linear_result;
  // The fit as a whole: the final stage's termination and message ("time-domain polish: ..."
  // when polished); an interrupted linear stage ends the workflow with kUserInterrupt.
  FitSummary summary;
  bool polished() const { return linear_result.has_value(); }
};

// Runs the workflow. May be called from any thread; concurrent calls are independent (no
// global state besides NLopt's seed, which is set per global search).
//   config, model, dataset: as for Problem (the CALIB, its model and dataset, already loaded).
//   options:  warm start and held parameters (FitOptions).
//   observer: optional (nullptr = silent, never stops); receives progress lines when
//             config.solver.progress, OnLinearStageDone before a polish starts, and is polled by
//             ShouldStop.
// Throws, before anything is solved: std::invalid_argument for bad input (every rule of the
// CALIB format, for both problems, and FitOptions names that are not free parameters or values
// outside their bounds); std::runtime_error when the model cannot be evaluated at the initial
// values (linear mode) or the solver cannot be set up. Exceptions thrown by the observer's
// OnLinearStageDone propagate.
FitOutcome Fit(const CalibConfig& config, models::Model model, data::Dataset dataset, const FitOptions& options = {},
               FitObserver* observer = nullptr);

// A joint calibration (config.builds; docs/calibration_format.md "Joint calibration across
// builds"): one fit over the builds' models and datasets (BuildInput, in the order of
// config.builds; LoadBuilds reads them), with the shared and per-build parameters of the CALIB.
// `options.hold` is refused. With `polish:`, the time-domain polish runs on the joint problem of
// the builds' fitted models (each build's own plan), as for one build.
FitOutcome Fit(const CalibConfig& config, std::vector<BuildInput> builds, const FitOptions& options = {},
               FitObserver* observer = nullptr);

// What CheckFit found valid: the sizes of the problems Fit would solve.
struct FitCheck {
  int parameters = 0;          // free parameters of the linear stage
  int points = 0;              // operating points fitted
  int residuals = 0;           // residuals of the linear stage
  bool polish = false;         // a time-domain polish follows
  int polish_parameters = 0;   // its free parameters
};

// Applies every input rule Fit applies (both problems), solves nothing, and throws as Fit does
// before solving (std::invalid_argument for bad input). For `ttfit fit --check`: a CALIB is
// checked in a second, before a fit of minutes starts.
FitCheck CheckFit(const CalibConfig& config, models::Model model, data::Dataset dataset, const FitOptions& options = {});
FitCheck CheckFit(const CalibConfig& config, std::vector<BuildInput> builds, const FitOptions& options = {});

// Writes outcome's files to `dir` (WriteFitOutputs of the final stage, with the linear stage
// under fit.json "linear_fit" when polished). The linear stage's own files are the caller's
// (they are written before the polish starts: FitObserver::OnLinearStageDone).
void WriteFitOutputs(const std::string& dir, const FitOutcome& outcome);

}  // namespace ttfit::calibration
