// ttfit tune TUNE.yaml --out DIR: design parameters chosen against a TTFRF target over operating
// points (docs/tune_format.md). Parses the arguments, runs tune::RunTune and writes DIR through an
// OutputFolder (staged, locked, never mixed with another run's files).
#include "cli/checks.hpp"
#include "cli/command.hpp"
#include "common/interrupt.hpp"
#include "common/output_folder.hpp"
#include "common/yaml_text.hpp"
#include "estimation/tune/tune.hpp"

#include <fmt/format.h>

#include <cstdio>

namespace ttfit::cli {
namespace {

struct TuneArgs {
  std::string tune;
  std::string out = "tune_out";
  bool quiet = false;
  bool force = false;
  bool check = false;
};

int RunTuneCommand(const TuneArgs& a) {
  // from the start: a stop while the TUNE file and its model load (seconds on a loaded machine)
  // is reported like one during the search, not left to the default handler
  const InterruptGuard interrupt;
  models::Model model;
  tune::TuneConfig cfg = tune::LoadTuneConfig(a.tune, &model);
  if (a.quiet) cfg.solver.progress = false;
  if (a.check) {
    std::fputs(fmt::format("{}: valid: {} design parameter{}, {} point{}, {} constraint{}\n", a.tune, cfg.parameters.size(),
                           cfg.parameters.size() == 1 ? "" : "s", cfg.points.size(), cfg.points.size() == 1 ? "" : "s",
                           cfg.constraints.size(), cfg.constraints.size() == 1 ? "" : "s")
                   .c_str(),
               stdout);
    return kExitOk;
  }
  CheckOutputFolderHoldsNoInput("--out", a.out, {a.tune, cfg.model_path, cfg.confirm_plan});
  OutputFolder folder(a.out, "tune", a.force);
  folder.AddInputs({a.tune, cfg.model_path, cfg.confirm_plan});
  const tune::Tuner tuner(std::move(cfg), std::move(model));
  const tune::TuneResult r = tune::RunTune(
      tuner, [](const std::string& line) { std::fprintf(stderr, "%s\n", EscapeControl(line).c_str()); },
      [] { return InterruptGuard::Requested(); });
  if (InterruptGuard::Requested() || r.interrupted) {
    folder.Discard();
    std::fprintf(stderr, "ttfit tune: interrupted by %s; nothing written (%s left as it was)\n", InterruptGuard::SignalName(),
                 a.out.c_str());
    return 128 + (InterruptGuard::Signal() ? InterruptGuard::Signal() : 2);
  }
  std::fputs(tune::FormatTuneSummary(tuner, r).c_str(), stdout);
  tune::WriteTuneOutputs(folder.Staging().string(), tuner, r);
  folder.Publish("complete");
  std::fputs(fmt::format("results in {}/ (tune.json, tuned_values.csv, points.csv, robustness.csv, ttfrf.csv{}, tuned_model.yaml)\n",
                         a.out, r.confirmation ? ", confirm.csv" : "")
                 .c_str(),
             stdout);
  return r.feasible ? kExitOk : kExitFailure;
}

const RegisterCommand reg("tune", "Tune design parameters against a TTFRF target: DIR/tune.json, tuned_values.csv, "
                                  "points.csv, robustness.csv, ttfrf.csv, tuned_model.yaml",
                          [](CLI::App& sub) {
                            auto o = std::make_shared<TuneArgs>();
                            sub.add_option("tune", o->tune, "Tuning setup (TUNE.yaml)")->required()->check(CLI::ExistingFile);
                            sub.add_option("--out", o->out, "Output folder (refused when it holds results, see --force)")
                                ->capture_default_str();
                            sub.add_flag("--force", o->force, "Replace an output folder that holds results, as a whole");
                            sub.add_flag("--quiet", o->quiet, "No progress lines on stderr");
                            sub.add_flag("--check", o->check, "Check the TUNE file and its model, solve nothing, write nothing");
                            return [o] { return RunTuneCommand(*o); };
                          });

}  // namespace
}  // namespace ttfit::cli
