// Fit of the shipped one_stage_td_locked campaign (issue 5 benchmark): 4 speeds; damper
// stiffness, ATF (viscous) damping and a 4-knot friction table (model_effects.yaml via
// calibrate_effects.yaml: 3-16 Hz, 36 tones per point, magnitude + fn + zeta terms).
//   1. linear mode, one LM start from the CALIB's initial values (the fit of the goal),
//   2. the plain alternative on the same problem: Ceres' serial central differences of the
//      whole residual vector (no reuse of unaffected points, no threads), and the ratio,
//   3. linear mode as shipped (3 starts: the initial values and two Latin-hypercube starts),
//   4. time mode (the CVODE virtual test of the dataset's own plan, 36 single-tone records of
//      13 s per point) started from the linear fit (initial_from its values), with the
//      describing-function model's Jacobian (solver.jacobian: linear),
//   4b. the surrogate fit of 4 with every record settled instead of starting at its periodic
//      steady state (the virtual test before periodic states), and the ratio,
//   5. the plain alternative in time mode: one forward-difference Jacobian of the time-domain
//      residuals, point by point and column by column on one thread (what one LM iteration
//      with numeric derivatives of the virtual test costs), against the whole fit of 4.
// Prints wall time, model (point) evaluations, final cost, fn/zeta errors and fitted values.
#include "estimation/calibration/calibration.hpp"
#include "estimation/data/dataset.hpp"
#include "models/model_loader.hpp"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>

namespace {

using namespace ttfit;

const std::string kCampaign = std::string(TTFIT_SOURCE_DIR) + "/configs/campaigns/one_stage_td_locked";

struct Run {
  std::unique_ptr<calibration::Problem> problem;
  calibration::FitResult r;
  std::vector<std::string> names;
};

Run Fit(calibration::CalibConfig c) {
  c.solver.progress = false;
  Run out;
  out.problem = std::make_unique<calibration::Problem>(c, models::LoadModel(c.model_path), data::ReadDataset(c.dataset_path));
  out.r = calibration::RunFit(*out.problem);
  for (const auto& fp : out.problem->parameters()) out.names.push_back(fp.name);
  return out;
}

void Print(const char* label, const Run& run) {
  const auto& r = run.r;
  std::printf("  %-44s %8.3f s  %6ld point evaluations%s  cost %.5e  rms %.4f dB  converged %d\n", label, r.wall_s,
              r.evaluations,
              r.linear_evaluations ? fmt::format(" (+ {} linear)", r.linear_evaluations).c_str() : "", r.cost,
              r.rms_error_db, r.converged);
  std::string errs;
  for (const auto& m : r.modal) {
    errs += fmt::format("  {}: fn {} zeta {} |", m.id, m.fn_error_pct ? fmt::format("{:+.3f} %", *m.fn_error_pct) : "n/a",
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
  std::printf("fit of one_stage_td_locked (4 speeds; stiffness, ATF damping, 4-knot friction table; 3-16 Hz)\n");
  calibration::CalibConfig one = base;
  one.solver.multistart = 1;
  (void)Fit(one);  // warm-up: the describing-function table and the page cache
  const Run lin = Fit(one);
  Print("linear, 1 start (engine: reuse, threads)", lin);
  calibration::CalibConfig plain = one;
  plain.solver.jacobian = calibration::JacobianKind::Plain;
  plain.solver.threads = 1;
  const Run pl = Fit(plain);
  Print("linear, 1 start, plain (serial central FD)", pl);
  std::printf("  ratio plain/engine: %.2fx wall time, %.2fx point evaluations\n", pl.r.wall_s / lin.r.wall_s,
              static_cast<double>(pl.r.evaluations) / static_cast<double>(lin.r.evaluations));
  const Run lin3 = Fit(base);
  Print("linear, as shipped (3 starts)", lin3);

  // time mode from the linear fit's values
  const std::filesystem::path tmp = std::filesystem::temp_directory_path() / "ttfit_fit_benchmark_linear.json";
  {
    nlohmann::json j;
    for (size_t k = 0; k < lin.names.size(); ++k) j["parameters"][lin.names[k]]["si"]["value"] = lin.r.value_si[k];
    std::ofstream(tmp) << j.dump();
  }
  calibration::CalibConfig tm = base;
  tm.mode = calibration::EvalMode::Time;
  tm.initial_from = tmp.string();
  tm.solver.multistart = 1;
  tm.solver.jacobian = calibration::JacobianKind::Linear;
  const Run t = Fit(tm);
  Print("time, from the linear fit (linear Jacobian)", t);
  std::printf("  wall time per point evaluation (2 threads): linear %.3f ms, time %.0f ms\n",
              1e3 * lin.r.wall_s / static_cast<double>(lin.r.evaluations),
              1e3 * t.r.wall_s / static_cast<double>(t.r.evaluations));
  calibration::CalibConfig ts = tm;
  ts.solver.method = calibration::SolverMethod::Surrogate;
  const Run s = Fit(ts);
  Print("time, from the linear fit (surrogate steps)", s);
  std::printf("  ratio LM / surrogate: %.2fx wall time, %.2fx virtual tests\n", t.r.wall_s / s.r.wall_s,
              static_cast<double>(t.r.evaluations) / static_cast<double>(s.r.evaluations));
  // The same surrogate fit with every record settled (the code before periodic steady states).
  calibration::CalibConfig tss = ts;
  tss.polish.periodic = false;
  const Run ss = Fit(tss);
  Print("time, surrogate steps, settle path", ss);
  std::printf("  ratio settle path / periodic steady state: %.2fx wall time\n", ss.r.wall_s / s.r.wall_s);

  // plain alternative in time mode: one serial forward-difference Jacobian at the start
  {
    calibration::CalibConfig c = tm;
    c.solver.threads = 1;
    const calibration::Problem p(c, models::LoadModel(c.model_path), data::ReadDataset(c.dataset_path));
    const auto t0 = std::chrono::steady_clock::now();
    std::vector<double> u = p.InitialScaled(), r0(static_cast<size_t>(p.num_residuals())), r1(r0.size());
    bool ok = p.Residuals(u.data(), r0.data());
    for (int j = 0; j < p.num_parameters() && ok; ++j) {
      std::vector<double> up = u;
      up[static_cast<size_t>(j)] += p.fd_step() * std::max(1.0, std::abs(u[static_cast<size_t>(j)]));
      ok = p.Residuals(up.data(), r1.data());
    }
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::printf("  time, plain: one serial forward-difference Jacobian   %8.3f s  %6ld point evaluations%s\n", wall,
                p.evaluations(), ok ? "" : "  (an evaluation failed)");
    std::printf("  ratio plain Jacobian / whole engine time fit: %.2fx wall time\n", wall / t.r.wall_s);
  }
  std::filesystem::remove(tmp);
  return 0;
}
