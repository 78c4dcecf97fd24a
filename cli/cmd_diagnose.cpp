// ttfit diagnose CALIB.yaml [--out DIR] [--apply N|EFFECT:TARGET [--hold-absorbed]] [--rounds auto|K]: which physical effect the
// calibrated model is missing (docs/diagnosis.md). Parses the arguments, runs the diagnosis
// library round by round and writes DIR through an OutputFolder.
#include "cli/checks.hpp"
#include "cli/command.hpp"
#include "common/atomic_file.hpp"
#include "common/interrupt.hpp"
#include "common/output_folder.hpp"
#include "estimation/calibration/calibration.hpp"
#include "estimation/data/dataset.hpp"
#include "estimation/diagnosis/diagnose.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cstdio>
#include <sstream>

namespace ttfit::cli {
namespace {

struct DiagnoseArgs {
  std::string calib;
  std::string out = "diagnose_out";
  bool force = false;
  bool quiet = false;
  std::string apply;           // round 1's candidate to apply: its rank or EFFECT:TARGET; "" = none
  bool hold_absorbed = false;  // apply its held variant (the absorbing CALIB parameter held)
  std::string rounds;          // "auto" or K; "" = one round, nothing applied (unless --apply)
  int jobs = 2;
  double threshold = 10;
  double min_gain = 10;        // %
  double simpler_share = 80;   // %
  std::vector<std::string> effects;
  bool no_confirm = false;
  bool no_leave_one_speed_out = false;
};

int ParseRounds(const std::string& r) {
  if (r.empty()) return 1;
  if (r == "auto") return 5;
  int k = 0;
  for (char c : r) {
    if (c < '0' || c > '9' || k > 100) throw std::invalid_argument(fmt::format("--rounds: '{}' is not 'auto' or a whole number 1..100", r));
    k = 10 * k + (c - '0');
  }
  if (k < 1 || k > 100) throw std::invalid_argument(fmt::format("--rounds: '{}' is not 'auto' or a whole number 1..100", r));
  return k;
}

// --apply's candidate: a 1-based rank of round 1, or the effect and target ("viscous_damping:
// pump_turbine-hub"), which name the same candidate however the round ranks it.
struct ApplyChoice {
  int rank = 0;  // 0: by name
  std::string effect, target;
};

ApplyChoice ParseApply(const std::string& text) {
  ApplyChoice c;
  const bool digits = !text.empty() && text.size() <= 4 && std::all_of(text.begin(), text.end(), [](char ch) {
    return ch >= '0' && ch <= '9';
  });
  if (digits) {
    c.rank = std::stoi(text);
    if (c.rank < 1) throw std::invalid_argument(fmt::format("--apply: '{}' is not a rank 1.. or EFFECT:TARGET", text));
    return c;
  }
  const auto colon = text.find(':');
  if (colon == std::string::npos || colon == 0 || colon + 1 == text.size()) {
    throw std::invalid_argument(fmt::format("--apply: '{}' is not a rank 1.. or EFFECT:TARGET", text));
  }
  c.effect = text.substr(0, colon);
  c.target = text.substr(colon + 1);
  return c;
}

// The index of the chosen candidate in `candidates`, or -1.
template <class C, class Name>
int FindChoice(const ApplyChoice& c, const std::vector<C>& candidates, Name name) {
  if (c.rank > 0) return c.rank <= static_cast<int>(candidates.size()) ? c.rank - 1 : -1;
  for (size_t i = 0; i < candidates.size(); ++i) {
    const auto& [effect, target] = name(candidates[i]);
    if (effect == c.effect && target == c.target) return static_cast<int>(i);
  }
  return -1;
}

int RunDiagnoseRounds(const DiagnoseArgs& a);

int RunDiagnose(const DiagnoseArgs& a) {
  try {
    return RunDiagnoseRounds(a);
  } catch (const std::exception&) {
    // a fit stopped by SIGINT / SIGTERM fails: report the interrupt, not the failure
    if (!InterruptGuard::Requested()) throw;
    std::fprintf(stderr, "ttfit diagnose: interrupted by %s; nothing written (%s left as it was)\n",
                 InterruptGuard::SignalName(), a.out.c_str());
    return 128 + InterruptGuard::Signal();
  }
}

int RunDiagnoseRounds(const DiagnoseArgs& a) {
  const int max_rounds = ParseRounds(a.rounds);
  const bool choosing = !a.apply.empty();
  const ApplyChoice choice = choosing ? ParseApply(a.apply) : ApplyChoice{};
  const bool applying = choosing || !a.rounds.empty();
  if (a.hold_absorbed && !choosing) {
    throw std::invalid_argument("--hold-absorbed: needs --apply (the candidate whose held variant to apply)");
  }
  for (const auto& e : a.effects) {
    bool known = false;
    std::string names;
    for (const auto& eff : diagnosis::EffectCatalog()) {
      known = known || eff->name() == e;
      names += (names.empty() ? "" : ", ") + eff->name();
    }
    if (!known) throw std::invalid_argument(fmt::format("--effects: unknown effect '{}' (known: {})", e, names));
  }
  const calibration::CalibConfig cfg = calibration::LoadCalibConfig(a.calib);
  calibration::RequireSingleBuild(cfg, "ttfit diagnose");
  CheckOutputFolderHoldsNoInput("--out", a.out, {a.calib, cfg.model_path, cfg.dataset_path, cfg.plan_path, cfg.initial_from});
  const data::Dataset ds = data::ReadDataset(cfg.dataset_path);
  const InterruptGuard interrupt;
  OutputFolder folder(a.out, "diagnose", a.force);
  folder.AddInputs({cfg.model_path, cfg.dataset_path, cfg.plan_path});
  diagnosis::DiagnoseOptions opt;
  opt.jobs = a.jobs;
  opt.threshold = a.threshold;
  opt.min_gain = a.min_gain / 100;
  opt.simpler_share = a.simpler_share / 100;
  opt.effects = a.effects;
  opt.confirm = !a.no_confirm;
  opt.leave_one_speed_out = !a.no_leave_one_speed_out;
  opt.should_stop = [] { return InterruptGuard::Requested(); };
  if (!a.quiet) opt.progress = [](const std::string& line) { std::fprintf(stderr, "%s\n", line.c_str()); };

  std::vector<diagnosis::Stage> stages;
  std::vector<diagnosis::Round> rounds;
  stages.push_back(diagnosis::LoadStage(a.calib, ds, opt));
  std::string summary = "calibrated model:\n" + diagnosis::FormatStage(stages.back());
  std::fputs(summary.c_str(), stdout);
  if (choosing) {
    const auto cands = diagnosis::EnumerateCandidates(stages.back(), opt);
    if (FindChoice(choice, cands, [](const diagnosis::Candidate& c) { return std::pair(c.effect, c.target); }) < 0) {
      throw std::invalid_argument(choice.rank > 0 ? fmt::format("--apply {}: round 1 has {} candidates", a.apply, cands.size())
                                                  : fmt::format("--apply {}: round 1 has no candidate {} on {}", a.apply,
                                                                choice.effect, choice.target));
    }
  }
  std::string failure;  // a round that could not be applied: what was done is still written
  for (int r = 1; r <= max_rounds; ++r) {
    rounds.push_back(diagnosis::DiagnoseStage(stages.back(), ds, opt));
    if (InterruptGuard::Requested()) break;
    const auto& round = rounds.back();
    std::string text = "\n" + diagnosis::FormatRound(stages.back(), round, r);
    int pick = round.winner;
    if (r == 1 && choosing) {
      pick = FindChoice(choice, round.candidates,
                        [](const diagnosis::Scored& c) { return std::pair(c.candidate.effect, c.candidate.target); });
      if (pick < 0 || !round.candidates[static_cast<size_t>(pick)].evaluated) {
        throw std::invalid_argument(fmt::format("--apply {}: not among round 1's {} fitted candidates", a.apply, round.evaluated));
      }
      const auto& held = round.candidates[static_cast<size_t>(pick)];
      if (a.hold_absorbed && (held.absorbed.empty() || held.held_full_params_si.empty())) {
        throw std::invalid_argument(fmt::format("--hold-absorbed: candidate {} ({} on {}) has no held variant (no note "
                                                "says a CALIB parameter may have absorbed it)",
                                                pick + 1, held.candidate.effect, held.candidate.target));
      }
    }
    if (!applying || pick < 0) {
      std::fputs(text.c_str(), stdout);
      summary += text;
      break;
    }
    const auto& c = round.candidates[static_cast<size_t>(pick)];
    try {
      stages.push_back(diagnosis::ApplyCandidate(stages.back(), c, ds, a.out, r, opt, r == 1 && a.hold_absorbed));
    } catch (const std::exception& e) {
      failure = fmt::format("round {}: {} on {} could not be applied: {}", r, c.candidate.effect, c.candidate.target,
                            e.what());
      text += "  " + failure + "\n";
      std::fputs(text.c_str(), stdout);
      summary += text;
      break;
    }
    const auto& before = stages[stages.size() - 2].figures;
    const auto& after = stages.back().figures;
    text += fmt::format("  applied {}. {} on {}{}: refitted, rms {:.3f} -> {:.3f} dB, cost {:.4g} -> {:.4g}\n", pick + 1,
                        c.candidate.effect, c.candidate.target,
                        r == 1 && a.hold_absorbed ? " with " + c.correlated_with + " held" : "", before.rms_db,
                        after.rms_db, before.cost, after.cost);
    text += diagnosis::FormatStage(stages.back());
    std::fputs(text.c_str(), stdout);
    std::fflush(stdout);
    summary += text;
  }
  if (InterruptGuard::Requested()) {
    folder.Discard();
    std::fprintf(stderr, "ttfit diagnose: interrupted by %s; nothing written (%s left as it was)\n",
                 InterruptGuard::SignalName(), a.out.c_str());
    return 128 + (InterruptGuard::Signal() ? InterruptGuard::Signal() : 2);
  }
  const auto& dir = folder.Staging();
  for (size_t i = 1; i < stages.size(); ++i) {
    WriteFileAtomically((dir / fmt::format("model_r{}.yaml", i)).string(), stages[i].model_text);
    WriteFileAtomically((dir / fmt::format("calibrate_r{}.yaml", i)).string(), stages[i].calib_text);
  }
  WriteFileAtomically((dir / "diagnosis.json").string(), diagnosis::DiagnosisJson(stages, rounds));
  WriteFileAtomically((dir / "history.json").string(), diagnosis::HistoryJson(stages));
  if (stages.size() > 1) {
    summary += fmt::format("\nhistory: rms {:.3f} dB", stages.front().figures.rms_db);
    for (size_t i = 1; i < stages.size(); ++i) summary += fmt::format(" -> {:.3f} dB", stages[i].figures.rms_db);
    summary += fmt::format(" ({} effect{} added)\nnext: ttfit fit {}/calibrate_r{}.yaml --out fit_r{}\n",
                           stages.size() - 1, stages.size() == 2 ? "" : "s", a.out, stages.size() - 1,
                           stages.size() - 1);
    std::fputs(summary.substr(summary.rfind("\nhistory:")).c_str(), stdout);
  }
  WriteFileAtomically((dir / "summary.txt").string(), summary);
  folder.Publish(failure.empty() ? "complete" : "stopped: " + failure);
  std::fputs(fmt::format("results in {}/ (diagnosis.json, history.json, summary.txt{})\n", a.out,
                         stages.size() > 1 ? ", model_rK.yaml and calibrate_rK.yaml per applied effect" : "")
                 .c_str(),
             stdout);
  if (!failure.empty()) {
    std::fprintf(stderr, "ttfit diagnose: error: %s\n", EscapeControl(failure).c_str());
    return kExitFailure;
  }
  return kExitOk;
}

const RegisterCommand reg(
    "diagnose", "Name the physical effect a calibrated model is missing: fit every candidate of the effect catalog, rank by BIC",
    [](CLI::App& sub) {
      auto o = std::make_shared<DiagnoseArgs>();
      sub.add_option("calib", o->calib, "Calibration setup (CALIB.yaml)")->required()->check(CLI::ExistingFile);
      sub.add_option("--out", o->out, "Output folder (refused when it holds results, see --force)")->capture_default_str();
      sub.add_flag("--force", o->force, "Replace an output folder that holds results, as a whole");
      sub.add_flag("--quiet", o->quiet, "No progress lines on stderr");
      sub.add_option("--apply", o->apply,
                     "Apply round 1's candidate of this rank, or EFFECT:TARGET (e.g. viscous_damping:pump_turbine-hub): "
                     "write DIR/model_r1.yaml and DIR/calibrate_r1.yaml, refit");
      sub.add_flag("--hold-absorbed", o->hold_absorbed,
                   "With --apply: apply that candidate's held variant, the CALIB parameter that may have absorbed it (its "
                   "note) held at its start value and left out of the fit");
      sub.add_option("--rounds", o->rounds,
                     "Rounds of diagnose -> apply the winner -> refit: 'auto' (until no candidate passes, at most 5) or K; "
          "without it one round, nothing applied");
      sub.add_option("--jobs", o->jobs, "Candidate fits at a time")->check(Integer(1, kMaxThreads))->capture_default_str();
      sub.add_option("--threshold", o->threshold, "A finding must lower the BIC by more than this")
          ->check(Real(0, 1e9))
          ->capture_default_str();
      sub.add_option("--min-gain", o->min_gain, "... and the cost by at least this many percent")
          ->check(Real(0, 100, "%"))
          ->capture_default_str();
      sub.add_option("--simpler-share", o->simpler_share,
                     "A confirmed finding is compared in the virtual test with a runner-up of fewer free parameters that lowers "
                     "the BIC at least this many percent as much (the simpler one ranks first where it fits as well)")
          ->check(Real(0, 100, "%"))
          ->capture_default_str();
      sub.add_flag("--no-confirm", o->no_confirm,
                   "Do not confirm a finding in the virtual test of the CALIB's plan (linear mode only)");
      sub.add_flag("--no-leave-one-speed-out", o->no_leave_one_speed_out,
                   "Do not score the finding by how it predicts each test speed from the others (one refit per speed)");
      sub.add_option("--effects", o->effects, "Only these effects of the catalog (names, comma separated)")->delimiter(',');
      return [o] { return RunDiagnose(*o); };
    });

}  // namespace
}  // namespace ttfit::cli
