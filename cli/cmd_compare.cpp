// ttfit compare CALIB.yaml [--model MODEL.yaml] | MODEL.yaml DATA.h5: where a model fails
// against measured TTFRFs (docs/compare.md). Parses the arguments, runs diagnosis::CompareFiles,
// prints the summary and, with --out, writes DIR through an OutputFolder (staged, locked, never
// mixed with another run's files). No physics here.
#include "cli/checks.hpp"
#include "cli/command.hpp"
#include "common/output_folder.hpp"
#include "estimation/calibration/calibration.hpp"
#include "estimation/diagnosis/compare.hpp"

#include <fmt/format.h>

#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>

namespace ttfit::cli {
namespace {

struct CompareArgs {
  std::string first;    // CALIB.yaml, or MODEL.yaml with a dataset
  std::string dataset;  // DATA.h5 (the MODEL DATA form)
  std::string model;    // --model
  std::string out;      // "" = print only
  bool quiet = false;
  bool force = false;
};

// A joint calibration (CALIB builds:): every build at the joint start values, each build's
// summary, and with --out DIR/builds/NAME/compare.json and residuals.csv.
int RunJointCompare(const CompareArgs& a, const calibration::CalibConfig& cfg) {
  if (!a.model.empty()) {
    throw std::invalid_argument(fmt::format("{}: --model: a joint calibration has one model per build; compare a fitted build "
                                            "with its own CALIB and --model DIR/builds/NAME/fitted_model.yaml (a joint fit "
                                            "writes each build's compare.json there already)",
                                            cfg.source));
  }
  std::optional<OutputFolder> folder;
  if (!a.out.empty()) {
    std::vector<std::string> inputs = calibration::CalibInputFiles(cfg);
    inputs.insert(inputs.begin(), a.first);
    CheckOutputFolderHoldsNoInput("--out", a.out, inputs);
    folder.emplace(a.out, "compare", a.force);
    folder->AddInputs(inputs);
  }
  const calibration::Problem joint(cfg, calibration::LoadBuilds(cfg));
  const std::vector<double> u0 = joint.InitialScaled();
  const std::vector<double> full = joint.FullParams(u0.data());
  for (int b = 0; b < joint.num_builds(); ++b) {
    const std::string& name = cfg.builds[static_cast<size_t>(b)].name;
    const diagnosis::Comparison c = diagnosis::CompareBuild(joint, full, b);
    if (!a.quiet) std::fputs(fmt::format("build {}:\n{}\n", name, diagnosis::FormatCompareSummary(c)).c_str(), stdout);
    if (folder) diagnosis::WriteCompareOutputs((folder->Staging() / "builds" / name).string(), c);
  }
  if (folder) {
    folder->Publish("complete");
    std::fputs(fmt::format("results in {}/ (per build in builds/NAME/: compare.json, residuals.csv)\n", a.out).c_str(), stdout);
  }
  return kExitOk;
}

int RunCompare(const CompareArgs& a) {
  diagnosis::CheckCompareArguments(a.first, a.dataset, a.model);
  if (a.dataset.empty()) {
    const calibration::CalibConfig cfg = calibration::LoadCalibConfig(a.first);
    if (!cfg.builds.empty()) return RunJointCompare(a, cfg);
  }
  // Refuses a busy or used DIR before any work; creates nothing yet.
  std::optional<OutputFolder> folder;
  if (!a.out.empty()) {
    // --force replaces DIR as a whole: never a folder that holds what is compared
    std::vector<std::string> inputs = {a.first, a.dataset, a.model};
    if (a.dataset.empty()) {  // the CALIB form: its model, dataset, plan and initial_from too
      const std::vector<std::string> files = calibration::CalibInputFiles(calibration::LoadCalibConfig(a.first));
      inputs.insert(inputs.end(), files.begin(), files.end());
    }
    CheckOutputFolderHoldsNoInput("--out", a.out, inputs);
    folder.emplace(a.out, "compare", a.force);
  }
  calibration::CalibConfig cfg;
  const diagnosis::Comparison c = diagnosis::CompareFiles(a.first, a.dataset, a.model, &cfg);
  if (!a.quiet) std::fputs(diagnosis::FormatCompareSummary(c).c_str(), stdout);
  if (folder) {
    folder->AddInputs({cfg.model_path, cfg.dataset_path, cfg.plan_path, a.model});
    diagnosis::WriteCompareOutputs(folder->Staging().string(), c);
    folder->Publish("complete");
    std::fputs(fmt::format("results in {}/ (compare.json, residuals.csv)\n", a.out).c_str(), stdout);
  }
  return kExitOk;
}

const RegisterCommand reg("compare",
                          "Where a model fails against measured TTFRFs: residuals with their sigmas, fn/zeta errors, "
                          "trends over speed, flags; DIR/compare.json, residuals.csv",
                          [](CLI::App& sub) {
                            auto o = std::make_shared<CompareArgs>();
                            sub.add_option("calib", o->first,
                                           "Calibration setup (CALIB.yaml), or a model (MODEL.yaml) followed by a dataset")
                                ->required()
                                ->check(CLI::ExistingFile);
                            sub.add_option("dataset", o->dataset,
                                           "Dataset (.h5, .hdf5, .csv, .mat) to compare MODEL.yaml with: every point and "
                                           "tone, no targets")
                                ->check(CLI::ExistingFile);
                            sub.add_option("--model", o->model,
                                           "Compare this model (e.g. a fit's fitted_model.yaml) instead of the CALIB's, "
                                           "against the CALIB's data")
                                ->check(CLI::ExistingFile);
                            sub.add_option("--out", o->out,
                                           "Output folder for compare.json and residuals.csv (refused when it holds "
                                           "results, see --force); default: print only");
                            sub.add_flag("--force", o->force, "Replace an output folder that holds results, as a whole");
                            sub.add_flag("--quiet", o->quiet, "No summary on stdout");
                            return [o] { return RunCompare(*o); };
                          });

}  // namespace
}  // namespace ttfit::cli
