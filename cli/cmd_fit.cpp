// ttfit fit CALIB.yaml --out DIR: calibrate a model against a dataset (docs/calibration_format.md).
#include "cli/command.hpp"
#include "estimation/calibration/calibration.hpp"
#include "estimation/data/dataset.hpp"
#include "models/model_loader.hpp"

#include <fmt/format.h>

#include <cstdio>
#include <optional>

namespace ttfit::cli {
namespace {

struct FitOptions {
  std::string calib;
  std::string out = "fit_out";
  bool quiet = false;
};

int RunFit(const FitOptions& o) {
  calibration::CalibConfig cfg = calibration::LoadCalibConfig(o.calib);
  if (o.quiet) cfg.solver.progress = false;
  models::Model model = models::LoadModel(cfg.model_path);
  data::Dataset ds = data::ReadDataset(cfg.dataset_path);
  const data::Dataset ds_polish = cfg.polish.enabled ? ds : data::Dataset{};
  const calibration::Problem problem(cfg, std::move(model), std::move(ds));  // all input checks
  // the polish's problem is checked before the linear fit runs, too
  std::optional<calibration::Problem> polish;
  if (cfg.polish.enabled) {
    calibration::FitResult at_initial;
    for (const auto& fp : problem.parameters()) at_initial.value_si.push_back(fp.initial_si);
    polish.emplace(calibration::PolishCalibConfig(cfg, problem, at_initial), calibration::FittedModel(problem, at_initial),
                   ds_polish);
  }
  const calibration::FitResult r = calibration::RunFit(problem);
  std::fputs(calibration::FormatSummary(problem, r).c_str(), stdout);
  if (polish) {
    // the linear stage's results are kept whatever happens to the (long) polish
    calibration::WriteFitOutputs(o.out + "/linear_fit", problem, r);
    std::fputs(fmt::format("linear fit results in {}/linear_fit/\n\ntime-domain polish from the linear fit:\n", o.out).c_str(),
               stdout);
    const calibration::Problem tp(calibration::PolishCalibConfig(cfg, problem, r), calibration::FittedModel(problem, r),
                                  ds_polish);
    const calibration::FitResult rt = calibration::RunFit(tp);
    calibration::WriteFitOutputs(o.out, tp, rt, {&problem, &r});
    std::fputs(calibration::FormatSummary(tp, rt).c_str(), stdout);
    std::fputs(fmt::format("results in {}/ (fit.json with the linear fit under linear_fit, parameters.csv, "
                           "modal_errors.csv, fitted_model.yaml)\n", o.out).c_str(), stdout);
    return rt.converged ? kExitOk : kExitFailure;
  }
  calibration::WriteFitOutputs(o.out, problem, r);
  std::fputs(fmt::format("results in {}/ (fit.json, parameters.csv, modal_errors.csv, fitted_model.yaml)\n", o.out).c_str(),
             stdout);
  return r.converged ? kExitOk : kExitFailure;
}

const RegisterCommand reg("fit", "Calibrate a model against measured TTFRFs: DIR/fit.json, parameters.csv, "
                                 "modal_errors.csv, fitted_model.yaml",
                          [](CLI::App& sub) {
                            auto o = std::make_shared<FitOptions>();
                            sub.add_option("calib", o->calib, "Calibration setup (CALIB.yaml)")
                                ->required()
                                ->check(CLI::ExistingFile);
                            sub.add_option("--out", o->out, "Output folder")->capture_default_str();
                            sub.add_flag("--quiet", o->quiet, "No progress lines on stderr");
                            return [o] { return RunFit(*o); };
                          });

}  // namespace
}  // namespace ttfit::cli
