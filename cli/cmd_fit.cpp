// ttfit fit CALIB.yaml --out DIR: calibrate a model against a dataset (docs/calibration_format.md).
// Parses the arguments, runs calibration::Fit and writes DIR through an OutputFolder (staged,
// locked, never mixed with another run's files).
#include "cli/checks.hpp"
#include "cli/command.hpp"
#include "common/interrupt.hpp"
#include "common/output_folder.hpp"
#include "common/yaml_text.hpp"
#include "estimation/calibration/calibration.hpp"
#include "estimation/calibration/fit.hpp"
#include "estimation/data/dataset.hpp"
#include "estimation/diagnosis/compare.hpp"
#include "models/model_loader.hpp"

#include <fmt/format.h>

#include <cstdio>

namespace ttfit::cli {
namespace {

struct FitArgs {
  std::string calib;
  std::string out = "fit_out";
  bool quiet = false;
  bool force = false;
  bool check = false;
};

// Progress lines on stderr, the linear stage's files published as DIR/linear_fit/ before the
// polish starts, SIGINT/SIGTERM as a stop request.
class CliObserver final : public calibration::FitObserver {
 public:
  CliObserver(OutputFolder& folder, std::string out) : folder_(folder), out_(std::move(out)) {}
  void OnProgress(const std::string& line) override { std::fprintf(stderr, "%s\n", line.c_str()); }
  void OnLinearStageDone(const calibration::Problem& problem, const calibration::FitResult& r) override {
    std::fputs(calibration::FormatSummary(problem, r).c_str(), stdout);
    // the linear stage's results are kept whatever happens to the (long) polish
    calibration::WriteFitOutputs((folder_.Staging() / "linear_fit").string(), problem, r);
    folder_.Publish("linear stage only");
    linear_published_ = true;
    std::fputs(fmt::format("linear fit results in {}/linear_fit/\n\ntime-domain polish from the linear fit:\n", out_).c_str(),
               stdout);
    std::fflush(stdout);
  }
  bool ShouldStop() override { return InterruptGuard::Requested(); }
  bool linear_published() const { return linear_published_; }

 private:
  OutputFolder& folder_;
  std::string out_;
  bool linear_published_ = false;
};

// `ttfit fit --check`'s line: what was found valid ("joint calibration of 4 builds, " in front
// for a joint CALIB).
int PrintCheck(const FitArgs& a, const std::string& what, const calibration::FitCheck& c) {
  std::fputs(fmt::format("{}: valid: {}{} free parameter{}, {} point{}, {} residuals{}\n", a.calib, what, c.parameters,
                         c.parameters == 1 ? "" : "s", c.points, c.points == 1 ? "" : "s", c.residuals,
                         c.polish ? fmt::format("; a time-domain polish of {} parameters follows", c.polish_parameters)
                                  : std::string())
                 .c_str(),
             stdout);
  return kExitOk;
}

// An interrupted fit: nothing of it published but a linear stage published before the polish.
// Returns the exit code (128 + the signal).
int Interrupted(OutputFolder& folder, const CliObserver& observer, const std::string& out) {
  folder.Discard();
  std::fprintf(stderr, "ttfit fit: interrupted by %s; %s\n", InterruptGuard::Requested() ? InterruptGuard::SignalName() : "request",
               observer.linear_published()
                   ? fmt::format("{} holds the linear stage only (manifest.json status \"linear stage only\")", out).c_str()
                   : fmt::format("nothing written ({} left as it was)", out).c_str());
  return 128 + (InterruptGuard::Signal() ? InterruptGuard::Signal() : 2);
}

bool WasInterrupted(const calibration::FitOutcome& out) {
  return InterruptGuard::Requested() || out.summary.termination == calibration::Termination::kUserInterrupt;
}

// A joint calibration (CALIB builds:): one fit over every build, fit.json & co. for the whole,
// and builds/NAME/ with each build's fitted model, compare.json and residuals.csv.
int RunJointFit(const FitArgs& a, const calibration::CalibConfig& cfg) {
  std::vector<calibration::BuildInput> builds = calibration::LoadBuilds(cfg);
  if (a.check) {
    return PrintCheck(a, fmt::format("joint calibration of {} builds, ", cfg.builds.size()),
                      calibration::CheckFit(cfg, std::move(builds)));
  }
  const InterruptGuard interrupt;
  OutputFolder folder(a.out, "fit", a.force);
  folder.AddInputs(calibration::CalibInputFiles(cfg));
  CliObserver observer(folder, a.out);
  const calibration::FitOutcome out = calibration::Fit(cfg, std::move(builds), {}, &observer);
  if (WasInterrupted(out)) return Interrupted(folder, observer, a.out);
  std::fputs(calibration::FormatSummary(*out.problem, out.result).c_str(), stdout);
  calibration::WriteFitOutputs(folder.Staging().string(), out);
  // each build's fitted model against its own data, as `ttfit compare` of its fitted model
  std::string compared = ", compare.json and residuals.csv";
  for (int b = 0; b < out.problem->num_builds(); ++b) {
    const std::string name = cfg.builds[static_cast<size_t>(b)].name;
    try {
      const diagnosis::Comparison c = diagnosis::CompareBuild(*out.problem, out.result.full_params_si, b);
      diagnosis::WriteCompareOutputs((folder.Staging() / "builds" / name).string(), c);
    } catch (const std::exception& e) {  // the fit stands whatever the comparison's trouble
      compared = " (compare.json missing where a warning says why)";
      std::fprintf(stderr, "ttfit fit: warning: build '%s': no compare.json: %s\n", name.c_str(), EscapeControl(e.what()).c_str());
    }
  }
  folder.Publish("complete");
  std::fputs(fmt::format("results in {}/ (fit.json{}, fit.mat, parameters.csv, modal_errors.csv; per build in builds/NAME/: "
                         "fitted_model.yaml{})\n",
                         a.out, out.polished() ? " with the linear fit under linear_fit" : "", compared)
                 .c_str(),
             stdout);
  return out.result.converged ? kExitOk : kExitFailure;
}

int RunFit(const FitArgs& a) {
  calibration::CalibConfig cfg = calibration::LoadCalibConfig(a.calib);
  if (a.quiet) cfg.solver.progress = false;
  if (!a.check) {
    std::vector<std::string> inputs = calibration::CalibInputFiles(cfg);
    inputs.insert(inputs.begin(), a.calib);
    CheckOutputFolderHoldsNoInput("--out", a.out, inputs);
  }
  if (!cfg.builds.empty()) return RunJointFit(a, cfg);
  models::Model model = models::LoadModel(cfg.model_path);
  data::Dataset ds = data::ReadDataset(cfg.dataset_path);
  if (a.check) return PrintCheck(a, "", calibration::CheckFit(cfg, std::move(model), std::move(ds)));
  const InterruptGuard interrupt;
  // Refuses a busy or used DIR before anything is solved (OutputFolderBusy: exit 1,
  // OutputFolderExists: exit 2, reported by main as one escaped line); creates nothing yet: a
  // missing parent of DIR is made when the first version is staged, after Fit has checked the
  // CALIB, so a refused fit leaves no folder behind.
  OutputFolder folder(a.out, "fit", a.force);
  folder.AddInputs(calibration::CalibInputFiles(cfg));
  CliObserver observer(folder, a.out);
  const calibration::FitOutcome out = calibration::Fit(cfg, std::move(model), std::move(ds), {}, &observer);
  if (WasInterrupted(out)) return Interrupted(folder, observer, a.out);
  std::fputs(calibration::FormatSummary(*out.problem, out.result).c_str(), stdout);
  calibration::WriteFitOutputs(folder.Staging().string(), out);
  // The fitted model against the data tone by tone (what `ttfit compare` of fitted_model.yaml
  // gives): compare.json and residuals.csv, which `ttfit report` draws. A model that cannot be
  // evaluated there leaves the fit's own files as they are and says why.
  std::string compared = ", compare.json, residuals.csv";
  try {
    diagnosis::Comparison c = diagnosis::Compare(*out.problem, out.result.full_params_si, diagnosis::CompareOptionsFor(cfg));
    c.calib = cfg.source;
    diagnosis::WriteCompareOutputs(folder.Staging().string(), c);
  } catch (const std::exception& e) {  // the fit stands whatever the comparison's trouble
    compared.clear();
    std::fprintf(stderr, "ttfit fit: warning: no compare.json: %s\n", EscapeControl(e.what()).c_str());
  }
  folder.Publish("complete");
  std::fputs(fmt::format("results in {}/ (fit.json{}, fit.mat, parameters.csv, modal_errors.csv, fitted_model.yaml{})\n", a.out,
                         out.polished() ? " with the linear fit under linear_fit" : "", compared)
                 .c_str(),
             stdout);
  return out.result.converged ? kExitOk : kExitFailure;
}

const RegisterCommand reg("fit", "Calibrate a model against measured TTFRFs: DIR/fit.json, fit.mat, parameters.csv, "
                                 "modal_errors.csv, fitted_model.yaml",
                          [](CLI::App& sub) {
                            auto o = std::make_shared<FitArgs>();
                            sub.add_option("calib", o->calib, "Calibration setup (CALIB.yaml)")
                                ->required()
                                ->check(CLI::ExistingFile);
                            sub.add_option("--out", o->out, "Output folder (refused when it holds results, see --force)")
                                ->capture_default_str();
                            sub.add_flag("--force", o->force, "Replace an output folder that holds results, as a whole");
                            sub.add_flag("--quiet", o->quiet, "No progress lines on stderr");
                            sub.add_flag("--check", o->check,
                                         "Check the CALIB, its model and dataset (every rule of both stages), "
                                         "solve nothing, write nothing");
                            return [o] { return RunFit(*o); };
                          });

}  // namespace
}  // namespace ttfit::cli
