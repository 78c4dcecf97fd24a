// Clutch records with state events (issue 17): Modelica's OneWayClutch (2 s, the freewheel
// locking and releasing, a pulsed normal force) and CoupledClutches (1.5 s, three clutches
// sticking, breaking away and opening) simulated by CVODE with exact stick-slip switching, at
// the simulator's default (rtol 1e-10), the reference tests' (rtol 1e-9) and the virtual test's
// records' (rtol 1e-7) tolerances: wall time per run (mean of many), steps, RHS and Jacobian
// evaluations, restarts at events, and the worst pointwise error against Modelica's reference in
// % of the 2e-3 tube (mode codes more than 1e-6 s from its events). The ratio printed is each
// tolerance's time over the default's in the same run.
// Plain main: `bench_clutch_benchmark [--quick]`.
#include "benchmarks/bench_timing.hpp"
#include "models/assembly.hpp"
#include "models/model_loader.hpp"
#include "models/simulation/simulator.hpp"
#include "tests/reference/msl/tube.hpp"

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

using namespace ttfit;

namespace {

struct Example {
  const char* model;
  const char* reference;
};

}  // namespace

int main(int argc, char** argv) {
  std::setvbuf(stdout, nullptr, _IOLBF, 0);
  const bool quick = argc > 1 && std::strcmp(argv[1], "--quick") == 0;
  const int reps = quick ? 5 : 50;
  const std::string root = TTFIT_SOURCE_DIR;
  const std::vector<Example> examples = {{"msl_one_way_clutch.yaml", "OneWayClutch.csv"},
                                         {"msl_coupled_clutches.yaml", "CoupledClutches.csv"}};
  for (const Example& ex : examples) {
    const std::string model_path = root + "/configs/models/" + ex.model;
    const std::string ref_path = root + "/tests/reference/msl/" + ex.reference;
    const models::Model m = models::LoadModel(model_path);
    const reference::Csv ref = reference::ReadCsv(ref_path);
    std::vector<double> t = ref.cols[0];
    t.erase(std::unique(t.begin(), t.end()), t.end());
    std::vector<std::string> signals;
    for (size_t k = 1; k < ref.names.size(); ++k)
      if (!reference::IsEventInstantFlag(ref.names[k])) signals.push_back(ref.names[k]);
    const models::Assembly a(*m.network, m.parameters.values(), models::OperatingPoint{});
    double worst = 0;
    for (const auto& [signal, tube] : reference::CompareWithReference(model_path, ref_path)) {
      worst = std::max(worst, reference::JudgedError(signal, tube));
    }
    struct Tol {
      const char* name;
      models::SimulationOptions o;
    };
    models::SimulationOptions tight;
    tight.rtol = 1e-9, tight.atol_angle = 1e-11, tight.atol_speed = 1e-9;
    models::SimulationOptions record;
    record.rtol = models::kRecordRtol;
    const std::vector<Tol> tols = {{"rtol 1e-10 (the default)", models::SimulationOptions{}},
                                   {"rtol 1e-9 (the reference tests')", tight},
                                   {"rtol 1e-7 (the virtual test's records')", record}};
    double first = 0;
    for (const Tol& tol : tols) {
      models::SimulationResult r;
      const double s = bench::TimeIt(reps, [&] {
        models::Simulator sim(a, tol.o);
        sim.ResetToInitialConditions();
        r = sim.Run(t, signals, nullptr);
      });
      if (first == 0) first = s;
      std::printf("%-20s %-40s %7.3f ms per run (%zu samples over %.2g s); steps %5ld, RHS %6ld, Jacobians %4ld, restarts %3ld; "
                  "time ratio to the default %.2f\n",
                  ex.reference, tol.name, 1e3 * s, t.size(), t.back(), r.steps, r.rhs_evaluations, r.jacobian_evaluations, r.events,
                  s / first);
    }
    std::printf("%-20s worst pointwise error at rtol 1e-9: %.2f %% of the 2e-3 tube's half-height\n", ex.reference, 100 * worst);
  }
  return 0;
}
