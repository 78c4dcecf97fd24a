// Fit of the shipped one_stage_td_locked campaign (issue 5 benchmark): 4 speeds; damper
// stiffness, ATF (viscous) damping and a 4-knot friction table (model_effects.yaml via
// calibrate_effects.yaml), in
//   - linear mode (describing-function TTFRF, the shipped CALIB: 3-16 Hz, fn/zeta terms, 3 starts),
//   - the plain alternative on the same problem: Ceres' serial central differences of the whole
//     residual vector (no reuse of unaffected points, no threads), and the ratio,
//   - time mode (the CVODE virtual test of the dataset's own plan) REDUCED: started from the
//     linear fit (initial_from its values), 9.4-10.0 Hz (4 tones = 4 single-tone records per
//     point), magnitude term only, at most 2 LM iterations. The full plan (36 records of 13 s
//     per point in 3-16 Hz) costs ~1.3 s of CPU per point evaluation, far beyond 30 s per fit.
// Prints wall time, model (point) evaluations, final cost, fn/zeta errors and knot values.
#include "estimation/calibration/calibration.hpp"
#include "estimation/data/dataset.hpp"
#include "models/model_loader.hpp"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

namespace {

using namespace ttfit;

const std::string kCampaign = std::string(TTFIT_SOURCE_DIR) + "/configs/campaigns/one_stage_td_locked";

struct Run {
  calibration::FitResult r;
  std::vector<std::string> names;
};

Run Fit(calibration::CalibConfig c) {
  c.solver.progress = false;
  const calibration::Problem p(c, models::LoadModel(c.model_path), data::ReadDataset(c.dataset_path));
  Run out{calibration::RunFit(p), {}};
  for (const auto& fp : p.parameters()) out.names.push_back(fp.name);
  return out;
}

void Print(const char* label, const Run& run) {
  const auto& r = run.r;
  std::printf("  %-34s %8.2f s  %7ld point evaluations  cost %.4e  rms %.4f dB  converged %d\n", label, r.wall_s,
              r.evaluations, r.cost, r.rms_error_db, r.converged);
  std::string errs;
  for (const auto& m : r.modal) {
    errs += fmt::format("  {}: fn {:+.3f} % zeta {} |", m.id, m.fn_error_pct ? *m.fn_error_pct : NAN,
                        m.zeta_error_pct ? fmt::format("{:+.2f} %", *m.zeta_error_pct) : std::string("n/a"));
  }
  std::printf("   %s\n", errs.c_str());
  std::string vals;
  for (size_t j = 0; j < run.names.size(); ++j) vals += fmt::format("  {} = {:.5g} (SI)", run.names[j], r.value_si[j]);
  std::printf("   %s\n", vals.c_str());
}

}  // namespace

int main() {
  const calibration::CalibConfig base = calibration::LoadCalibConfig(kCampaign + "/calibrate_effects.yaml");
  if (!std::filesystem::exists(base.dataset_path)) {
    std::printf("dataset %s missing (ttfit synth); nothing to benchmark\n", base.dataset_path.c_str());
    return 0;
  }
  std::printf("fit of one_stage_td_locked (4 speeds; stiffness, ATF damping, 4-knot friction table)\n");
  const Run lin = Fit(base);
  Print("linear, engine (parallel FD, reuse)", lin);
  calibration::CalibConfig plain = base;
  plain.solver.jacobian = "plain";
  plain.solver.threads = 1;
  const Run pl = Fit(plain);
  Print("linear, plain (serial FD, no reuse)", pl);
  std::printf("  ratio plain/engine: %.2fx wall time, %.2fx point evaluations\n", pl.r.wall_s / lin.r.wall_s,
              static_cast<double>(pl.r.evaluations) / static_cast<double>(lin.r.evaluations));

  // time mode (reduced, see the header), from the linear fit's values
  const std::filesystem::path tmp = std::filesystem::temp_directory_path() / "ttfit_fit_benchmark_linear.json";
  {
    nlohmann::json j;
    for (size_t k = 0; k < lin.names.size(); ++k) j["parameters"][lin.names[k]]["si"]["value"] = lin.r.value_si[k];
    std::ofstream(tmp) << j.dump();
  }
  calibration::CalibConfig tm = base;
  tm.mode = calibration::EvalMode::Time;
  tm.initial_from = tmp.string();
  tm.bands = {{9.4, 10.0}};
  tm.objective = {};
  tm.objective.magnitude_db = 1;
  tm.solver.multistart = 1;
  tm.solver.max_iterations = 2;
  const Run t = Fit(tm);
  Print("time (reduced: 4 records/point, 2 it.)", t);
  std::printf("  time/linear wall time ratio: %.1fx (per point evaluation: linear %.2f ms, time %.0f ms)\n",
              t.r.wall_s / lin.r.wall_s, 1e3 * lin.r.wall_s / static_cast<double>(lin.r.evaluations),
              1e3 * t.r.wall_s / static_cast<double>(t.r.evaluations));
  std::filesystem::remove(tmp);
  return 0;
}
