// The regression suite (docs/regression.md): every shipped campaign fitted as a user fits it
// (linear; with its time-domain polish where its CALIB has one), the shipped diagnosis, and per
// case the figures a change must not worsen: fitted parameters against the truth the dataset
// was made from (% error; table knots as % of the table's largest true value), the largest fn
// and zeta errors, the rms error, the rank of the true hidden effect; with wall time and model
// evaluations. Compared with the committed baseline (benchmarks/regression/baseline.json): one
// table with every change; exit 1 when an accuracy figure worsens beyond its tolerance or a
// true effect loses rank (benchmarks/regression/compare.hpp). Time is a ratio, never a failure.
//
//   bench_regression [--quick] [--baseline FILE] [--out FILE] [--write-baseline]
//     --quick           the reduced suite of scripts/check (linear fits of six CALIBs, the
//                       shipped diagnosis; seconds)
//     --write-baseline  write the run as the new baseline (FILE) instead of comparing
#include "benchmarks/bench_timing.hpp"
#include "benchmarks/regression/compare.hpp"
#include "common/atomic_file.hpp"
#include "estimation/calibration/calibration.hpp"
#include "estimation/calibration/fit.hpp"
#include "estimation/data/dataset.hpp"
#include "estimation/diagnosis/diagnose.hpp"
#include "models/model_loader.hpp"
#include "models/units.hpp"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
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

json FitCase(const fs::path& calib, bool polished) {
  calibration::CalibConfig cfg = calibration::LoadCalibConfig(calib.string());
  if (!polished) cfg.polish.enabled = false;
  cfg.solver.progress = false;
  const data::Dataset ds = data::ReadDataset(cfg.dataset_path);
  bench::Stopwatch sw;
  const calibration::FitOutcome out = calibration::Fit(cfg, models::LoadModel(cfg.model_path), ds);
  const double seconds = sw.Seconds();
  const auto& p = *out.problem;
  const auto& r = out.result;
  json figures = json::object();
  const fs::path truth_file = calib.parent_path() / "truth.yaml";
  if (fs::exists(truth_file)) {
    const models::Model truth = models::LoadModel(truth_file.string());
    double worst = 0;
    bool any = false;
    for (size_t j = 0; j < p.parameters().size(); ++j) {
      const auto& fp = p.parameters()[j];
      const std::optional<double> t = TruthOf(truth, fp);
      if (!t) continue;
      double scale = std::abs(*t);
      if (fp.table_x) scale = TableScale(truth, fp.name.substr(0, fp.name.find('[')));
      if (!(scale > 0)) continue;
      const double err = 100 * (r.value_si[j] - *t) / scale;
      figures[fp.name + "_error_pct"] = err;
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
  const std::string id = fmt::format("fit {}/{} {}", calib.parent_path().filename().string(), calib.stem().string(),
                                     polished ? "polished" : "linear");
  return {{"id", id}, {"figures", figures}, {"seconds", seconds}};
}

// The shipped diagnosis: one_stage_td_locked's baseline hides speed-dependent friction on the
// damper (configs/campaigns/README.md). Its rank in round 1, and the fall of the rms it gives.
json DiagnoseCase() {
  const fs::path calib = kRoot / "configs/campaigns/one_stage_td_locked/calibrate.yaml";
  const calibration::CalibConfig cfg = calibration::LoadCalibConfig(calib.string());
  const data::Dataset ds = data::ReadDataset(cfg.dataset_path);
  diagnosis::DiagnoseOptions opt;
  opt.jobs = 2;
  bench::Stopwatch sw;
  const diagnosis::Stage stage = diagnosis::LoadStage(calib.string(), ds, opt);
  const diagnosis::Round round = diagnosis::DiagnoseStage(stage, ds, opt);
  json figures = json::object();
  for (size_t i = 0; i < round.candidates.size(); ++i) {
    const auto& c = round.candidates[i];
    if (c.candidate.effect == "speed_friction" && c.candidate.target == "damper_fric") {
      figures["true_effect_rank"] = i + 1;
      figures["true_effect_rms_db"] = c.figures.rms_db;
      figures["true_effect_delta_bic"] = c.delta_bic;
      break;
    }
  }
  figures["winner_is_true_effect"] =
      round.winner >= 0 && round.candidates[static_cast<size_t>(round.winner)].candidate.effect == "speed_friction" ? 1 : 0;
  figures["candidates"] = round.candidates.size();
  return {{"id", "diagnose one_stage_td_locked/calibrate"}, {"figures", figures}, {"seconds", sw.Seconds()}};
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
  std::string out_path;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--quick") {
      quick = true;
    } else if (a == "--write-baseline") {
      write = true;
    } else if ((a == "--baseline" || a == "--out") && i + 1 < argc) {
      (a == "--baseline" ? baseline_path : out_path) = argv[++i];
    } else {
      std::fprintf(stderr, "bench_regression: error: unknown argument '%s' (--quick, --baseline FILE, --out FILE, --write-baseline)\n",
                   a.c_str());
      return 2;
    }
  }
  std::vector<std::pair<fs::path, bool>> fits;
  if (quick) {
    for (const char* c : {"one_stage_td_locked/calibrate.yaml", "one_stage_td_locked/calibrate_effects.yaml",
                          "two_stage_td_locked/calibrate_effects.yaml", "dyno_2dof/calibrate.yaml", "ptva_sun/calibrate.yaml",
                          "ptva_ring/calibrate.yaml"}) {
      fits.emplace_back(kRoot / "configs/campaigns" / c, false);
    }
  } else {
    for (const fs::path& c : ShippedCalibs()) {
      fits.emplace_back(c, false);
      if (calibration::LoadCalibConfig(c.string()).polish.enabled) fits.emplace_back(c, true);
    }
  }
  json run = {{"format", "ttfit-regression"}, {"version", 1}, {"suite", quick ? "quick" : "full"}, {"cases", json::array()}};
  bench::Stopwatch total;
  const size_t n = fits.size() + 1;
  size_t k = 0;
  try {
    for (const auto& [calib, polished] : fits) {
      run["cases"].push_back(FitCase(calib, polished));
      std::fprintf(stderr, "regression: %zu/%zu %s (%.1f s)\n", ++k, n, run["cases"].back()["id"].get<std::string>().c_str(),
                   run["cases"].back()["seconds"].get<double>());
    }
    run["cases"].push_back(DiagnoseCase());
    std::fprintf(stderr, "regression: %zu/%zu %s (%.1f s)\n", ++k, n, run["cases"].back()["id"].get<std::string>().c_str(),
                 run["cases"].back()["seconds"].get<double>());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_regression: error: case %zu/%zu failed: %s\n", k + 1, n, e.what());
    return 1;
  }
  run["seconds"] = total.Seconds();
  if (!out_path.empty()) WriteFileAtomically(out_path, run.dump(2) + "\n");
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
