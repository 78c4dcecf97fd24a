// ttfit simulate MODEL.yaml --duration T [--interval DT] [--signals a,b] --out F.csv [--rtol R]
//   [--atol-angle A] [--atol-speed A] [--atol-state A] [--integrator auto|bdf|rk4]
// Free time simulation of a model (CVODE): starts from the node angles and speeds in the model
// file, the model's torque sources act, and the result is a CSV of `time` plus one column per
// signal (default: every sensor; with no sensors, every node's .phi and .w), doubles written
// to round-trip.
//
// `--plan PLAN.yaml` (a virtual test driven by a test plan) is a separate mode implemented in
// estimation/virtual_test by RunVirtualTest(); see RunPlanMode below, the one hook to fill in.
#include "cli/checks.hpp"
#include "cli/command.hpp"
#include "cli/output.hpp"
#include "models/assembly.hpp"
#include "models/model_loader.hpp"
#include "models/simulation/simulator.hpp"
#include "estimation/virtual_test/virtual_test.hpp"

#include <fmt/format.h>

#include <cmath>
#include <iostream>
#include <iterator>
#include <stdexcept>

namespace ttfit::cli {
namespace {

struct SimulateOptions {
  std::string model;
  double duration_s = 0;
  double interval_s = 1e-3;
  std::vector<std::string> signals;
  std::string out;
  double rtol = 0;                                        // 0: the mode's default (free 1e-10, --plan 1e-7)
  double atol_angle = 0, atol_speed = 0, atol_state = 0;  // 0: rtol times each state's scale
  std::string integrator;                                // empty: bdf (free), auto (--plan)
  std::string plan;  // --plan: virtual-test mode
  bool raw = false;  // --plan: keep raw time records
  std::string steady_state = "periodic";  // --plan: periodic | settle
};

// The integrator and tolerances the options ask for, over the mode's defaults in `so`.
void ApplyIntegratorOptions(const SimulateOptions& o, models::SimulationOptions& so) {
  if (o.integrator == "bdf") so.integrator = models::Integrator::Bdf;
  if (o.integrator == "rk4") so.integrator = models::Integrator::FixedRk4;
  if (o.integrator == "auto") so.integrator = models::Integrator::Auto;
  if (o.rtol > 0) so.rtol = o.rtol;
  if (o.atol_angle > 0) so.atol_angle = o.atol_angle;
  if (o.atol_speed > 0) so.atol_speed = o.atol_speed;
  if (o.atol_state > 0) so.atol_state = o.atol_state;
}

// ---- HOOK: --plan mode ----------------------------------------------------------------
// Virtual test (estimation/virtual_test, docs/virtual_test.md): writes the dataset to --out.
int RunPlanMode(const SimulateOptions& o) {
  if (o.out.empty()) throw std::invalid_argument("--plan: --out D.h5 is required");
  CheckOutputFile("--out", o.out, o.raw ? std::vector<std::string>{".h5", ".hdf5"} : std::vector<std::string>{".h5", ".hdf5", ".csv"});
  const models::Model m = models::LoadModel(o.model);
  const signal::TestPlan plan = signal::LoadTestPlan(o.plan);
  estimation::VirtualTestOptions vo;
  ApplyIntegratorOptions(o, vo.simulation);
  vo.keep_raw = o.raw;
  vo.progress = true;
  vo.periodic = o.steady_state == "periodic";
  const estimation::VirtualTestResult r = estimation::RunVirtualTest(m, plan, vo);
  data::WriteDataset(r.dataset, o.out);
  std::cerr << fmt::format("ttfit simulate: {} points -> {} ({:.2f} s)\n", r.dataset.points.size(), o.out, r.wall_time_s);
  for (size_t p = 0; p < r.points.size(); ++p) {
    const estimation::PointInfo& pi = r.points[p];
    std::cerr << fmt::format("  {}: {} records from their periodic state ({} periods), {} after a settle of {:.3g} s{}\n",
                             plan.points[p].label, pi.periodic_records, pi.periods, pi.settled_records, pi.settle_s,
                             pi.settle_reason.empty() ? "" : " (" + pi.settle_reason + ")");
  }
  return kExitOk;
}
// -----------------------------------------------------------------------------------------

int RunFreeSimulation(const SimulateOptions& o) {
  CheckOutputFile("--out", o.out, {".csv"});
  if (o.raw) throw std::invalid_argument("--raw: only with --plan");
  if (!(o.duration_s > 0) || !std::isfinite(o.duration_s)) {
    throw std::invalid_argument(fmt::format("--duration: must be a finite time > 0 s (got {})", o.duration_s));
  }
  if (!(o.interval_s > 0) || !std::isfinite(o.interval_s)) {
    throw std::invalid_argument(fmt::format("--interval: must be a finite time > 0 s (got {})", o.interval_s));
  }
  const double count = std::floor(o.duration_s / o.interval_s * (1 + 1e-12));
  if (count > kMaxSimulationSamples) {
    throw std::invalid_argument(fmt::format("--interval: {} s over {} s gives {:.3g} samples; at most {:g}", o.interval_s,
                                            o.duration_s, count, kMaxSimulationSamples));
  }
  const models::Model m = models::LoadModel(o.model);
  const models::Assembly a(*m.network, m.parameters.values(), models::OperatingPoint{});
  std::vector<std::string> signals = o.signals;
  if (signals.empty()) {
    for (const auto& s : m.network->sensors) signals.push_back(s.name);
  }
  if (signals.empty()) {
    for (const auto& n : m.network->nodes) {
      signals.push_back(n.name + ".phi");
      signals.push_back(n.name + ".w");
    }
  }
  std::vector<double> times;
  const long nt = static_cast<long>(count);
  times.reserve(static_cast<size_t>(nt) + 2);
  for (long k = 0; k <= nt; ++k) times.push_back(static_cast<double>(k) * o.interval_s);
  if (o.duration_s - times.back() > 1e-9 * o.interval_s) times.push_back(o.duration_s);

  models::SimulationOptions so;
  if (o.integrator == "auto") throw std::invalid_argument("--integrator: auto is for --plan; a free simulation takes bdf or rk4");
  ApplyIntegratorOptions(o, so);
  models::Simulator sim(a, so);
  sim.ResetToInitialConditions();
  const models::SimulationResult r = sim.Run(times, signals, nullptr);

  fmt::memory_buffer buf;
  fmt::format_to(std::back_inserter(buf), "time");
  for (const auto& n : r.names) fmt::format_to(std::back_inserter(buf), ",{}", n);
  buf.push_back('\n');
  for (size_t i = 0; i < r.time_s.size(); ++i) {
    fmt::format_to(std::back_inserter(buf), "{}", r.time_s[i]);
    for (const auto& col : r.values) fmt::format_to(std::back_inserter(buf), ",{}", col[i]);
    buf.push_back('\n');
  }
  WriteTextAtomic(o.out, fmt::to_string(buf));
  return kExitOk;
}

const RegisterCommand reg("simulate", "Free time simulation of a model (CVODE): CSV of time and signals", [](CLI::App& sub) {
  auto o = std::make_shared<SimulateOptions>();
  sub.add_option("model", o->model, "Model YAML file")->required()->check(CLI::ExistingFile);
  sub.add_option("--duration", o->duration_s, "Simulated time (s), in (0, 1e6]; at most 1e7 output samples")
      ->check(Real(0, 1e6, "s", true));
  sub.add_option("--interval", o->interval_s, "Output interval (s), in (0, 1000]")
      ->capture_default_str()
      ->check(Real(0, 1e3, "s", true));
  sub.add_option("--signals", o->signals,
                 "Signals: sensor names, node.phi, node.w, node.w_rpm, element.phi_rel, element.w_rel, element.tau, ... "
                 "(default: all sensors)")
      ->delimiter(',');
  sub.add_option("--out", o->out, "Output CSV file (default: stdout)");
  sub.add_option("--rtol", o->rtol,
                 "CVODE relative tolerance, in [1e-12, 0.1]; default 1e-10, with --plan 1e-7. Every state's absolute "
                 "tolerance is rtol times its scale: 1e-2 rad for angles, 1 rad/s for speeds, the element's for its "
                 "states (docs/virtual_test.md, Tolerances)")
      ->check(Real(1e-12, 0.1));
  sub.add_option("--atol-angle", o->atol_angle, "Absolute tolerance on every angle (rad), in (0, 1]; default rtol * 1e-2 rad")
      ->check(Real(0, 1, "rad", true));
  sub.add_option("--atol-speed", o->atol_speed, "Absolute tolerance on every speed (rad/s), in (0, 1]; default rtol * 1 rad/s")
      ->check(Real(0, 1, "rad/s", true));
  sub.add_option("--atol-state", o->atol_state,
                 "Absolute tolerance on every element state (in its own units), in (0, 1]; default rtol times the "
                 "state's scale")
      ->check(Real(0, 1, "", true));
  sub.add_option("--integrator", o->integrator,
                 "bdf (CVODE, the default of a free simulation), rk4 (fixed step), or with --plan auto (its default: "
                 "rk4 where it is stable in a few steps per sample, else bdf)")
      ->check(CLI::IsMember({"auto", "bdf", "rk4"}));
  sub.add_option("--plan", o->plan, "Test plan YAML: run a virtual test instead of a free simulation");
  sub.add_flag("--raw", o->raw, "--plan: keep the raw time records in the dataset");
  sub.add_option("--steady-state", o->steady_state,
                 "--plan: start each record at its periodic steady state (periodic) or after the settle time (settle)")
      ->capture_default_str()
      ->check(CLI::IsMember({"periodic", "settle"}));
  return [o] {
    if (!o->plan.empty()) return RunPlanMode(*o);
    return RunFreeSimulation(*o);
  };
});

}  // namespace
}  // namespace ttfit::cli
