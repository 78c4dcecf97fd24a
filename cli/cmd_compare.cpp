// ttfit compare CALIB.yaml [--model MODEL.yaml] | MODEL.yaml DATA.h5: where a model fails
// against measured TTFRFs (docs/compare.md). Parses the arguments, builds the calibration
// Problem, runs diagnosis::Compare, prints the summary and, with --out, writes DIR through an
// OutputFolder (staged, locked, never mixed with another run's files). No physics here.
#include "cli/command.hpp"
#include "common/output_folder.hpp"
#include "estimation/calibration/calibration.hpp"
#include "estimation/data/dataset.hpp"
#include "estimation/diagnosis/compare.hpp"
#include "models/model_loader.hpp"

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

bool IsDatasetPath(const std::string& path) {
  try {
    (void)data::FormatFromPath(path);
    return true;
  } catch (const std::exception&) {
    return false;
  }
}

int RunCompare(const CompareArgs& a) {
  if (!a.dataset.empty() && !a.model.empty()) {
    throw std::invalid_argument("--model: give either CALIB.yaml --model MODEL.yaml or MODEL.yaml DATA.h5, not both");
  }
  if (!a.dataset.empty() && !IsDatasetPath(a.dataset)) {
    throw std::invalid_argument(fmt::format("{}: not a dataset (.h5, .hdf5, .csv or .mat); the form is ttfit compare MODEL.yaml "
                                            "DATA.h5",
                                            a.dataset));
  }
  if (!a.model.empty()) calibration::RejectTruthFile(a.model, "--model");
  // Refuses a busy or used DIR before any work; creates nothing yet.
  std::optional<OutputFolder> folder;
  if (!a.out.empty()) folder.emplace(a.out, "compare", a.force);

  calibration::CalibConfig cfg;
  if (a.dataset.empty()) {
    cfg = calibration::LoadCalibConfig(a.first);
  } else {
    // MODEL DATA: every point, every tone, the most prominent peak of the lowest speed tracked
    calibration::RejectTruthFile(a.first, "model");
    cfg.source = a.dataset;
    cfg.model_path = a.first;
    cfg.dataset_path = a.dataset;
  }
  models::Model calib_model = models::LoadModel(cfg.model_path);
  const data::Dataset ds = data::ReadDataset(cfg.dataset_path);
  const diagnosis::CompareOptions options = diagnosis::CompareOptionsFor(cfg);
  const calibration::Problem calib(cfg, std::move(calib_model), ds);

  diagnosis::Comparison c;
  if (a.model.empty()) {
    // the CALIB's model at its file values, free parameters at their initial values (no fit)
    const std::vector<double> u0 = calib.InitialScaled();
    c = diagnosis::Compare(calib, calib.FullParams(u0.data()), options);
  } else {
    models::Model other = models::LoadModel(a.model);
    const std::vector<double> values = other.parameters.values();
    calibration::CalibConfig ocfg = cfg;  // same data, points, bands, objective; nothing free
    ocfg.model_path = a.model;
    ocfg.parameters.clear();
    ocfg.tables.clear();
    ocfg.initial_from.clear();
    ocfg.initial_si.clear();
    ocfg.polish = {};
    const calibration::Problem p(ocfg, std::move(other), ds);
    c = diagnosis::Compare(p, values, options, &calib);
    c.calib = cfg.source;
  }
  if (!a.dataset.empty()) c.calib.clear();  // MODEL DATA: no CALIB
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
