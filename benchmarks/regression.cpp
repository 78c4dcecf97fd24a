// The regression suite (docs/regression.md): every shipped campaign fitted as a user fits it
// (linear; with its time-domain polish where its CALIB has one), diagnoses of shipped campaigns
// (a hidden effect's rank; a control's "no finding"), the diagnosis scenarios on linear campaigns
// (tests/scenarios/diagnosis/linear_scenarios.hpp), the Modelica and chapter-2 references, and per
// case the figures a change must not worsen: fitted parameters against the truth the dataset
// was made from (% error; table knots as % of the table's largest true value), the largest fn
// and zeta errors, the rms error, the rank of the true hidden effect; with wall time and model
// evaluations. Compared with the committed baseline (benchmarks/regression/baseline.json): one
// table with every change; exit 1 when an accuracy figure worsens beyond its tolerance or a
// true effect loses rank (benchmarks/regression/compare.hpp). Time is a ratio, never a failure.
//
//   bench_regression [--quick] [--only TEXT] [--baseline FILE] [--out FILE] [--write-baseline]
//     --quick           the reduced suite of scripts/check (linear fits of seven CALIBs, the
//                       one_stage_td_locked diagnosis, the control scenario, the references;
//                       seconds)
//     --only TEXT       only the cases whose id contains TEXT; with --write-baseline they
//                       replace (or join) theirs in the baseline and the others stay
//     --write-baseline  write the run as the new baseline (FILE) instead of comparing
#include "benchmarks/bench_timing.hpp"
#include "benchmarks/regression/compare.hpp"
#include "common/atomic_file.hpp"
#include "estimation/calibration/calibration.hpp"
#include "estimation/calibration/fit.hpp"
#include "estimation/data/dataset.hpp"
#include "estimation/diagnosis/diagnose.hpp"
#include "estimation/tune/tune.hpp"
#include "models/model_loader.hpp"
#include "models/units.hpp"
#include "tests/reference/chapter2.hpp"
#include "tests/reference/msl/tube.hpp"
#include "tests/scenarios/diagnosis/linear_scenarios.hpp"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <functional>
#include <map>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;
using json = nlohmann::ordered_json;
using namespace ttfit;

const fs::path kRoot = TTFIT_SOURCE_DIR;

// The true value (SI) of a fitted parameter: the truth file's parameter of the same path, or,
// for a table knot, the truth table's knot at the same speed. nullopt when the truth has none.
std::optional<double> TruthOf(const models::Model& truth, const calibration::FreeParameter& fp) {
  if (!fp.table_x) {
    if (auto i = truth.parameters.Find(fp.name)) return truth.parameters[*i];
    return std::nullopt;
  }
  const std::string prefix = fp.name.substr(0, fp.name.find('['));
  for (int k : truth.parameters.TableKnots(prefix)) {
    const auto x = truth.parameters.info(k).table_x;
    if (x && std::abs(*x - *fp.table_x) <= 1e-9 * std::max(1.0, std::abs(*x))) return truth.parameters[k];
  }
  return std::nullopt;
}

double TableScale(const models::Model& truth, const std::string& prefix) {
  double m = 0;
  for (int k : truth.parameters.TableKnots(prefix)) m = std::max(m, std::abs(truth.parameters[k]));
  return m;
}

std::string FitId(const fs::path& calib, bool polished) {
  return fmt::format("fit {}/{} {}", calib.parent_path().filename().string(), calib.stem().string(),
                     polished ? "polished" : "linear");
}

json FitCase(const fs::path& calib, bool polished) {
  calibration::CalibConfig cfg = calibration::LoadCalibConfig(calib.string());
  if (!polished) cfg.polish.enabled = false;
  cfg.solver.progress = false;
  const bool joint = !cfg.builds.empty();
  bench::Stopwatch sw;
  const calibration::FitOutcome out =
      joint ? calibration::Fit(cfg, calibration::LoadBuilds(cfg))
            : calibration::Fit(cfg, models::LoadModel(cfg.model_path), data::ReadDataset(cfg.dataset_path));
  const double seconds = sw.Seconds();
  const auto& p = *out.problem;
  const auto& r = out.result;
  json figures = json::object();
  // the truth of each build: the campaign's truth.yaml, or for a joint CALIB the truth file
  // named by the synth sidecar of each build's dataset (DATA.truth.yaml: "truth_file: PATH",
  // relative to the project)
  std::vector<std::optional<models::Model>> truths;
  for (int b = 0; b < p.num_builds(); ++b) {
    fs::path t = calib.parent_path() / "truth.yaml";
    if (joint) {
      t.clear();
      std::ifstream in(fs::path(p.build_config(b).dataset_path).replace_extension(".truth.yaml"));
      for (std::string line; std::getline(in, line);) {
        if (line.rfind("truth_file: ", 0) == 0) t = kRoot / line.substr(12);
      }
    }
    truths.push_back(!t.empty() && fs::exists(t) ? std::optional<models::Model>(models::LoadModel(t.string())) : std::nullopt);
  }
  {
    double worst = 0;
    bool any = false;
    for (size_t j = 0; j < p.parameters().size(); ++j) {
      calibration::FreeParameter fp = p.parameters()[j];
      int b = 0;
      while (b + 1 < p.num_builds() && !p.BuildHolds(b, fp)) ++b;
      if (!truths[static_cast<size_t>(b)]) continue;
      const models::Model& truth = *truths[static_cast<size_t>(b)];
      const std::string name = fp.name;
      fp.name = fp.name.substr(0, fp.name.find('@'));  // a per-build parameter's path
      const std::optional<double> t = TruthOf(truth, fp);
      if (!t) continue;
      double scale = std::abs(*t);
      if (fp.table_x) scale = TableScale(truth, fp.name.substr(0, fp.name.find('[')));
      if (!(scale > 0)) continue;
      const double err = 100 * (r.value_si[j] - *t) / scale;
      figures[name + "_error_pct"] = err;
      worst = std::max(worst, std::abs(err));
      any = true;
    }
    if (any) figures["param_error_max_pct"] = worst;
  }
  double fn = 0, zeta = 0;
  for (const auto& m : r.modal) {
    if (m.fn_error_pct) fn = std::max(fn, std::abs(*m.fn_error_pct));
    if (m.zeta_error_pct) zeta = std::max(zeta, std::abs(*m.zeta_error_pct));
  }
  figures["fn_error_max_pct"] = fn;
  figures["zeta_error_max_pct"] = zeta;
  figures["rms_db"] = r.rms_error_db;
  figures["evaluations"] = r.evaluations;
  figures["converged"] = r.converged ? 1 : 0;
  return {{"id", FitId(calib, polished)}, {"figures", figures}, {"seconds", seconds}};
}

// The figures of one diagnosis round: the rank of the hidden effect (effect on target), its rms
// and dBIC, whether it wins, and with a truth model the largest error of its fitted values
// against the truth's at the same paths (%); a control (`effect` empty) must end without a finding.
json RoundFigures(const diagnosis::Round& round, const std::string& effect, const std::string& target,
                  const models::Model* truth = nullptr) {
  json figures = json::object();
  if (effect.empty()) {
    figures["no_false_finding_holds"] = round.winner < 0 ? 1 : 0;
  } else {
    for (size_t i = 0; i < round.candidates.size(); ++i) {
      const auto& c = round.candidates[i];
      if (c.candidate.effect == effect && c.candidate.target == target) {
        figures["true_effect_rank"] = i + 1;
        figures["true_effect_rms_db"] = c.figures.rms_db;
        figures["true_effect_delta_bic"] = c.delta_bic;
        if (truth) {  // every fitted value of the effect has its truth at the same path
          double worst = 0;
          for (const auto& v : c.values) {
            if (!truth->parameters.Find(v.path)) throw std::runtime_error("the truth has no " + v.path + " to score the effect by");
            const double t = truth->parameters.Get(v.path);  // each value against its own truth (none is zero)
            if (t == 0) throw std::runtime_error("the truth's " + v.path + " is zero: no relative error");
            worst = std::max(worst, 100 * std::abs(v.value_si - t) / std::abs(t));
          }
          figures["true_effect_error_max_pct"] = worst;
        }
        break;
      }
    }
    const auto* w = round.winner >= 0 ? &round.candidates[static_cast<size_t>(round.winner)] : nullptr;
    figures["winner_is_true_effect"] = w && w->candidate.effect == effect && w->candidate.target == target ? 1 : 0;
  }
  figures["candidates"] = round.candidates.size();
  return figures;
}

// One round of `ttfit diagnose` on a shipped campaign's CALIB (configs/campaigns/README.md names
// the effect its truth hides).
json DiagnoseCase(const std::string& campaign, const std::string& effect, const std::string& target) {
  const fs::path calib = kRoot / "configs/campaigns" / campaign / "calibrate.yaml";
  const calibration::CalibConfig cfg = calibration::LoadCalibConfig(calib.string());
  const data::Dataset ds = data::ReadDataset(cfg.dataset_path);
  diagnosis::DiagnoseOptions opt;
  opt.jobs = 2;
  bench::Stopwatch sw;
  const diagnosis::Stage stage = diagnosis::LoadStage(calib.string(), ds, opt);
  const diagnosis::Round round = diagnosis::DiagnoseStage(stage, ds, opt);
  return {{"id", "diagnose " + campaign + "/calibrate"}, {"figures", RoundFigures(round, effect, target)}, {"seconds", sw.Seconds()}};
}

// A diagnosis scenario on a shipped campaign as its test runs it (tests/scenarios/diagnosis):
// `calib_text` (empty: the shipped CALIB) on the shipped baseline, only `effects`, no
// virtual-test confirmation.
json ShippedScenarioCase(const std::string& id, const std::string& campaign, const std::string& calib_text,
                         const std::vector<std::string>& effects, const std::string& effect, const std::string& target) {
  const fs::path dir = kRoot / "configs/campaigns" / campaign;
  const data::Dataset ds = data::ReadDataset((kRoot / "datasets" / (campaign + ".h5")).string());
  diagnosis::DiagnoseOptions opt;
  opt.jobs = 2;
  opt.confirm = false;
  opt.effects = effects;
  bench::Stopwatch sw;
  const diagnosis::Stage stage =
      calib_text.empty() ? diagnosis::LoadStage((dir / "calibrate.yaml").string(), ds, opt)
                         : diagnosis::FitStage(calib_text, (dir / "calibrate_scenario.yaml").string(),
                                               testing::scenarios::ReadText((dir / "baseline.yaml").string()),
                                               (dir / "baseline.yaml").string(), ds, opt);
  const diagnosis::Round round = diagnosis::DiagnoseStage(stage, ds, opt);
  json figures = RoundFigures(round, effect, target);
  figures["baseline_rms_db"] = stage.figures.rms_db;
  return {{"id", "diagnose scenario " + id}, {"figures", figures}, {"seconds", sw.Seconds()}};
}

// A diagnosis scenario on a linear campaign (tests/scenarios/diagnosis/linear_scenarios.hpp): the
// campaign measured on its truth's linear TTFRF, one round over the whole catalog (no virtual-test
// confirmation: the data are the linear model's), scored against the truth.
json ScenarioCase(const testing::scenarios::LinearScenario& sc) {
  const data::Dataset ds = testing::scenarios::Campaign(sc);
  const models::Model truth = models::LoadModelFromString(sc.truth_text, "truth");
  diagnosis::DiagnoseOptions opt;
  opt.jobs = 2;
  opt.confirm = false;
  bench::Stopwatch sw;
  const diagnosis::Stage stage =
      diagnosis::FitStage(sc.calib_text, sc.Dir() + "calibrate.yaml", sc.base_text, sc.Dir() + "baseline.yaml", ds, opt);
  const diagnosis::Round round = diagnosis::DiagnoseStage(stage, ds, opt);
  json figures = RoundFigures(round, sc.effect, sc.target, &truth);
  figures["baseline_rms_db"] = stage.figures.rms_db;
  return {{"id", "diagnose scenario " + sc.id}, {"figures", figures}, {"seconds", sw.Seconds()}};
}

// Scenarios 2 and 8 (docs/diagnosis.md): the shipped one_stage_td_locked campaign with the loss
// factor held, diagnosed round after round as `--rounds auto` does: the two hidden effects must
// be found in their order (the friction law, then the ATF damping across the damper), then
// nothing; the damping against the truth's and the rms after each round.
json TwoEffectsCase() {
  const fs::path dir = kRoot / "configs/campaigns/one_stage_td_locked";
  const data::Dataset ds = data::ReadDataset((kRoot / "datasets/one_stage_td_locked.h5").string());
  diagnosis::DiagnoseOptions opt;
  opt.jobs = 2;
  bench::Stopwatch sw;
  std::vector<diagnosis::Stage> stages = {diagnosis::FitStage(testing::scenarios::OneStageCalibWithTheLossHeld(),
                                                              (dir / "calibrate_held_loss.yaml").string(),
                                                              testing::scenarios::ReadText((dir / "baseline.yaml").string()),
                                                              (dir / "baseline.yaml").string(), ds, opt)};
  std::vector<std::string> found;
  for (int round = 1; round <= 4; ++round) {
    const diagnosis::Round r = diagnosis::DiagnoseStage(stages.back(), ds, opt);
    if (r.winner < 0) break;
    const auto& w = r.candidates[static_cast<size_t>(r.winner)];
    found.push_back(w.candidate.effect + " on " + w.candidate.target);
    // ApplyCandidate writes nothing: the folder only makes the texts' relative paths
    stages.push_back(diagnosis::ApplyCandidate(stages.back(), w, ds, (fs::temp_directory_path() / "ttfit-regression").string(),
                                               round, opt));
  }
  json figures = json::object();
  figures["both_effects_in_order_holds"] =
      found == std::vector<std::string>{"speed_friction on damper_fric", "viscous_damping on pump_turbine-hub"} ? 1 : 0;
  figures["rounds"] = found.size();
  figures["baseline_rms_db"] = stages.front().figures.rms_db;
  figures["final_rms_db"] = stages.back().figures.rms_db;
  const double truth = models::LoadModel((dir / "truth.yaml").string()).parameters.Get("atf_damping.damping");
  for (const auto& [name, v] : stages.back().fitted_si) {
    if (name == "damping_damper.damping") figures["atf_damping_error_pct"] = 100 * std::abs(v - truth) / truth;
  }
  return {{"id", "diagnose scenario two effects in two rounds"}, {"figures", figures}, {"seconds", sw.Seconds()}};
}

// A Modelica Standard Library example simulated against its reference results
// (tests/reference/msl/): per signal, the largest pointwise error in % of the 2e-3 tube's
// half-height (100 = on the tube's edge), and whether every signal stays inside the tube (a
// clutch's mode code more than 1e-6 s from the reference's events: reference::JudgedError).
json MslCase(const std::string& model_file, const std::string& ref_file) {
  bench::Stopwatch sw;
  json figures = json::object();
  bool inside = true;
  for (const auto& [signal, tube] : reference::CompareWithReference((kRoot / "configs/models" / model_file).string(),
                                                                    (kRoot / "tests/reference/msl" / ref_file).string())) {
    const double judged = reference::JudgedError(signal, tube);
    figures[signal + "_tube_pct"] = 100 * judged;
    inside = inside && tube.violations == 0 && judged < 1.0;
  }
  figures["inside_tube_holds"] = inside ? 1 : 0;
  return {{"id", "reference msl " + fs::path(ref_file).stem().string()}, {"figures", figures}, {"seconds", sw.Seconds()}};
}

// Chapter 2's fixed-point tuning ratio (eq. 2.12) of the sun and ring planetary TVAs against the
// dissertation's values (tests/reference/tables/ptva_results.csv), in % of them.
json Chapter2Case() {
  bench::Stopwatch sw;
  std::ifstream in(kRoot / "tests/reference/tables/ptva_results.csv");
  std::string line;
  std::optional<double> sun, ring;
  while (std::getline(in, line)) {
    if (line.rfind("fixed_point_frequency_ratio_eq12,", 0) != 0) continue;
    std::stringstream ls(line);
    std::string cell[4];
    for (auto& c : cell) std::getline(ls, c, ',');
    sun = std::stod(cell[2]);
    ring = std::stod(cell[3]);
  }
  if (!sun || !ring) throw std::runtime_error("tests/reference/tables/ptva_results.csv: no fixed_point_frequency_ratio_eq12 row");
  json figures = json::object();
  for (auto [name, table] : {std::pair{"ptva_sun", *sun}, std::pair{"ptva_ring", *ring}}) {
    const double F = reference::PtvaFixedPointRatio(models::LoadModel((kRoot / "configs/models" / (std::string(name) + ".yaml")).string()));
    figures[std::string(name) + "_eq2_12_error_pct"] = 100 * (F - table) / table;
  }
  return {{"id", "reference chapter2 eq2.12"}, {"figures", figures}, {"seconds", sw.Seconds()}};
}

// The design tuner (docs/tune_format.md) against closed forms: the classical TVA's equal-peak
// optimum (the exact minimax of Nishihara & Asami 2002: stiffness and damping, in % of them),
// the two peaks' inequality of it and of the sun and ring pTVA tunings (% of the larger), with
// the tuner's evaluations.
json TuneCase() {
  bench::Stopwatch sw;
  json figures = json::object();
  long evaluations = 0;
  const auto run = [&](const std::string& file) {
    models::Model m;
    tune::TuneConfig c = tune::LoadTuneConfig((kRoot / "configs/tune" / file).string(), &m);
    c.solver.progress = false;
    c.confirm_plan.clear();  // the linear optimum only
    const tune::Tuner t(std::move(c), std::move(m));
    tune::TuneResult r = tune::RunTune(t);
    evaluations += r.evaluations;
    std::vector<double> peaks;
    for (const auto& p : r.after.points[0].peaks) {
      if (!p.at_band_edge) peaks.push_back(std::pow(10.0, p.db / 20.0));
    }
    if (peaks.size() != 2) throw std::runtime_error(file + ": the tuned design has " + std::to_string(peaks.size()) + " peaks, not 2");
    return std::make_pair(r.tuned_si, 100 * std::abs(peaks[0] - peaks[1]) / std::max(peaks[0], peaks[1]));
  };
  const double mu = 0.05, J2 = 0.05, w1 = 100;  // configs/models/tva_sdof.yaml
  const double s = std::sqrt(4 + 3 * mu);
  const double gamma = 2 / (1 + mu) * std::sqrt(2 * (16 + 23 * mu + 9 * mu * mu + 2 * (2 + mu) * s) / (3 * (64 + 80 * mu + 27 * mu * mu)));
  const double zeta = 0.25 * std::sqrt((8 + 9 * mu - 4 * s) / (1 + mu));
  const auto [tva, tva_peaks] = run("tva_den_hartog.yaml");
  figures["tva_stiffness_error_pct"] = 100 * (tva[0] / (J2 * std::pow(gamma * w1, 2)) - 1);
  figures["tva_damping_error_pct"] = 100 * (tva[1] / (2 * J2 * gamma * w1 * zeta) - 1);
  figures["tva_peak_inequality_pct"] = tva_peaks;
  figures["ptva_sun_peak_inequality_pct"] = run("ptva_sun.yaml").second;
  figures["ptva_ring_peak_inequality_pct"] = run("ptva_ring.yaml").second;
  figures["evaluations"] = evaluations;
  return {{"id", "reference tune equal peaks"}, {"figures", figures}, {"seconds", sw.Seconds()}};
}

std::vector<fs::path> ShippedCalibs() {
  std::vector<fs::path> out;
  for (const auto& d : fs::directory_iterator(kRoot / "configs/campaigns")) {
    if (!d.is_directory()) continue;
    for (const auto& f : fs::directory_iterator(d.path())) {
      const std::string name = f.path().filename().string();
      if (name.rfind("calibrate", 0) == 0 && f.path().extension() == ".yaml") out.push_back(f.path());
    }
  }
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  bool quick = false, write = false;
  std::string baseline_path = (kRoot / "benchmarks/regression/baseline.json").string();
  std::string out_path, only;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--quick") {
      quick = true;
    } else if (a == "--write-baseline") {
      write = true;
    } else if ((a == "--baseline" || a == "--out" || a == "--only") && i + 1 < argc) {
      (a == "--baseline" ? baseline_path : a == "--out" ? out_path : only) = argv[++i];
    } else {
      std::fprintf(stderr, "bench_regression: error: unknown argument '%s' (--quick, --only TEXT, --baseline FILE, --out FILE, "
                   "--write-baseline)\n", a.c_str());
      return 2;
    }
  }
  // Every case as (id, how to run it); the references and one diagnosis in both suites.
  std::vector<std::pair<std::string, std::function<json()>>> cases;
  auto fit = [&](const fs::path& calib, bool polished) {
    cases.emplace_back(FitId(calib, polished), [calib, polished] { return FitCase(calib, polished); });
  };
  if (quick) {
    for (const char* c : {"one_stage_td_locked/calibrate.yaml", "one_stage_td_locked/calibrate_effects.yaml",
                          "two_stage_td_locked/calibrate_effects.yaml", "dyno_2dof/calibrate.yaml", "ptva_sun/calibrate.yaml",
                          "ptva_ring/calibrate.yaml", "cpa_pinned_damper/calibrate_effects.yaml"}) {
      fit(kRoot / "configs/campaigns" / c, false);
    }
  } else {
    for (const fs::path& c : ShippedCalibs()) {
      const calibration::CalibConfig cfg = calibration::LoadCalibConfig(c.string());
      // a joint polish (cpa_study_joint/calibrate_polish: four builds' virtual tests, about 40
      // minutes) is measured in the README, not here; its linear stage is a case like any other
      fit(c, false);
      if (cfg.polish.enabled && cfg.builds.empty()) fit(c, true);
    }
  }
  auto diagnose = [&](const std::string& campaign, const std::string& effect, const std::string& target) {
    cases.emplace_back("diagnose " + campaign + "/calibrate", [=] { return DiagnoseCase(campaign, effect, target); });
  };
  diagnose("one_stage_td_locked", "speed_friction", "damper_fric");
  if (!quick) {
    diagnose("tritone_td_locked", "speed_friction", "damper_fric");  // the same effect, tri-tone data
    diagnose("open_tc_a", "flow_inertia", "turbine");                // chapter 4's reflected ATF inertia
    diagnose("open_tc_d", "", "");                                   // the control: nothing hidden
    diagnose("cpa_pinned_damper", "cpa_damping", "cpa");             // chapter 5: a variant baseline
    diagnose("cpa_amplitude", "cpa_friction", "cpa");                // chapter 5: friction from the amplitudes
    diagnose("one_stage_cd_locked", "sticking_coils", "damper");     // chapter 3: coils that stick as speed rises
  }
  // the diagnosis scenarios on linear campaigns (the control also in the quick suite)
  for (const auto& sc : testing::scenarios::LinearScenarios()) {
    if (quick && !sc.effect.empty()) continue;
    cases.emplace_back("diagnose scenario " + sc.id, [sc] { return ScenarioCase(sc); });
  }
  if (!quick) {
    cases.emplace_back("diagnose scenario two effects in two rounds", [] { return TwoEffectsCase(); });
    for (const char* c : {"open_tc_b", "open_tc_c"}) {  // chapter 4: the flow inertia of converters B and C
      cases.emplace_back(std::string("diagnose scenario flow_inertia ") + c, [c] {
        return ShippedScenarioCase(std::string("flow_inertia ") + c, c, "", testing::scenarios::OpenConverterCandidates(),
                                   "flow_inertia", "turbine");
      });
    }
    cases.emplace_back("diagnose scenario converter_curves open_tc_d", [] {  // chapter 4: D's K curve, held in its CALIB
      return ShippedScenarioCase("converter_curves open_tc_d", "open_tc_d", testing::scenarios::OpenTcDCalibWithTheKCurveHeld(),
                                 {"converter_curves", "flow_inertia", "added_inertia"}, "converter_curves",
                                 "converter.capacity_factor");
    });
  }
  cases.emplace_back("reference msl First", [] { return MslCase("msl_first.yaml", "First.csv"); });
  cases.emplace_back("reference msl Backlash", [] { return MslCase("msl_backlash.yaml", "Backlash.csv"); });
  cases.emplace_back("reference msl OneWayClutch", [] { return MslCase("msl_one_way_clutch.yaml", "OneWayClutch.csv"); });
  cases.emplace_back("reference msl CoupledClutches", [] { return MslCase("msl_coupled_clutches.yaml", "CoupledClutches.csv"); });
  cases.emplace_back("reference chapter2 eq2.12", [] { return Chapter2Case(); });
  cases.emplace_back("reference tune equal peaks", [] { return TuneCase(); });
  if (!only.empty()) {
    std::erase_if(cases, [&](const auto& c) { return c.first.find(only) == std::string::npos; });
    if (cases.empty()) {
      std::fprintf(stderr, "bench_regression: error: --only '%s' matches no case\n", only.c_str());
      return 2;
    }
  }
  json run = {{"format", "ttfit-regression"}, {"version", 1}, {"suite", quick ? "quick" : "full"}, {"cases", json::array()}};
  bench::Stopwatch total;
  const size_t n = cases.size();
  size_t k = 0;
  try {
    for (const auto& [id, runner] : cases) {
      run["cases"].push_back(runner());
      std::fprintf(stderr, "regression: %zu/%zu %s (%.1f s)\n", ++k, n, id.c_str(), run["cases"].back()["seconds"].get<double>());
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_regression: error: case %zu/%zu (%s) failed: %s\n", k + 1, n, cases[k].first.c_str(), e.what());
    return 1;
  }
  run["seconds"] = total.Seconds();
  if (!out_path.empty()) WriteFileAtomically(out_path, run.dump(2) + "\n");
  if (write && !only.empty()) {  // the cases run replace theirs in the baseline, the others stay
    std::ifstream bin(baseline_path);
    json merged = bin ? json::parse(std::string(std::istreambuf_iterator<char>(bin), std::istreambuf_iterator<char>()))
                      : json{{"format", "ttfit-regression"}, {"version", 1}, {"suite", "full"}, {"cases", json::array()}};
    for (const auto& c : run["cases"]) {
      auto& bc = merged["cases"];
      auto it = std::find_if(bc.begin(), bc.end(), [&](const json& x) { return x.at("id") == c.at("id"); });
      if (it != bc.end()) {
        *it = c;
      } else {
        bc.push_back(c);
      }
    }
    WriteFileAtomically(baseline_path, merged.dump(2) + "\n");
    std::printf("regression: %zu cases (--only '%s') in %.0f s merged into the baseline %s\n", run["cases"].size(), only.c_str(),
                total.Seconds(), baseline_path.c_str());
    return 0;
  }
  if (write) {
    WriteFileAtomically(baseline_path, run.dump(2) + "\n");
    std::printf("regression: %zu cases in %.0f s written as the baseline %s\n", run["cases"].size(), total.Seconds(),
                baseline_path.c_str());
    return 0;
  }
  std::ifstream in(baseline_path);
  if (!in) {
    std::fprintf(stderr, "bench_regression: error: %s: no baseline (make one with --write-baseline)\n", baseline_path.c_str());
    return 2;
  }
  const json baseline = json::parse(std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()));
  const auto changes = regression::Compare(baseline, run);
  std::fputs(regression::FormatChanges(changes, baseline, run).c_str(), stdout);
  const long fails = std::count_if(changes.begin(), changes.end(), [](const regression::Change& c) { return c.fails; });
  std::printf("\nregression (%s): %zu cases, %zu figures, %ld worse or lost, %.0f s\n", quick ? "quick" : "full", run["cases"].size(),
              changes.size(), fails, total.Seconds());
  return fails > 0 ? 1 : 0;
}
