// Fit timing in linear mode: the calibration engine (parallel central differences that only
// re-evaluate the points a parameter touches, cached point data) against a plain alternative a
// user might write (serial central differences of the whole residual vector, no reuse), in the
// same run, on the same synthetic problem. Prints wall time, model evaluations, final cost and
// the ratio. Problem: traditional TVA on the dyno (appendix A.1), 4 speeds x 291 tones,
// 4 free parameters (J3, tva.stiffness, tva.damping, shaft.damping), 3 seeded starts.
#include "estimation/calibration/calibration.hpp"
#include "models/assembly.hpp"
#include "models/linear.hpp"
#include "models/model_loader.hpp"
#include "models/units.hpp"

#include <benchmark/benchmark.h>
#include <fmt/format.h>

#include <chrono>
#include <cstdio>

namespace {

using namespace ttfit;

struct Setup {
  calibration::CalibConfig cfg;
  models::Model model;
  data::Dataset ds;
};

Setup MakeSetup(const std::string& jacobian) {
  Setup s;
  const std::string path = std::string(TTFIT_SOURCE_DIR) + "/configs/models/tva_traditional.yaml";
  s.model = models::LoadModel(path);
  std::vector<double> f;
  for (double x = 2; x <= 60 + 1e-9; x += 0.2) f.push_back(x);
  for (double rpm : {750.0, 1250.0, 1500.0, 2000.0}) {
    data::MeasuredPoint p;
    p.id = fmt::format("{:g}rpm", rpm);
    p.output_speed_rpm = rpm;
    p.dynamic_torque_Nm = 10;
    const models::Assembly a(*s.model.network, s.model.parameters.values(), {rpm * models::kRpmToRadPerS, 0, 10});
    const auto t = models::ComputeTtfrf(a, f);
    p.frequency_Hz = f;
    p.ttfrf = t.magnitude;
    p.phase_deg = t.phase_deg;
    s.ds.points.push_back(p);
  }
  auto& c = s.cfg;
  c.source = "bench";
  c.model_path = path;
  auto par = [](std::string path, std::string lo, std::string hi, calibration::Scale sc) {
    calibration::ParameterConfig p;
    p.path = path;
    p.lower = lo;
    p.upper = hi;
    p.scale = sc;
    p.where = "bench: " + path;
    return p;
  };
  c.parameters = {par("J3.inertia", "0.06 kg m^2", "0.1 kg m^2", calibration::Scale::Linear),
                  par("tva.stiffness", "350 Nm/rad", "550 Nm/rad", calibration::Scale::Linear),
                  par("tva.damping", "0.5 Nm s/rad", "5 Nm s/rad", calibration::Scale::Log),
                  par("shaft.damping", "0.1 Nm s/rad", "2 Nm s/rad", calibration::Scale::Log)};
  c.solver.multistart = 3;
  c.solver.include_initial = false;
  c.solver.seed = 5;
  c.solver.progress = false;
  c.solver.jacobian = jacobian;
  return s;
}

calibration::FitResult Fit(const std::string& jacobian) {
  Setup s = MakeSetup(jacobian);
  const calibration::Problem p(s.cfg, std::move(s.model), std::move(s.ds));
  return calibration::RunFit(p);
}

void BM_FitLinearEngine(benchmark::State& st) {
  for (auto _ : st) benchmark::DoNotOptimize(Fit("parallel").cost);
}
void BM_FitLinearPlain(benchmark::State& st) {
  for (auto _ : st) benchmark::DoNotOptimize(Fit("plain").cost);
}
BENCHMARK(BM_FitLinearEngine)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_FitLinearPlain)->Unit(benchmark::kMillisecond);

}  // namespace

int main(int argc, char** argv) {
  const auto a = Fit("parallel");
  const auto b = Fit("plain");
  std::printf("fit (linear, tva_traditional, 4 points x 291 tones, 4 parameters, 3 starts)\n");
  std::printf("  engine (parallel FD, reuse): %8.3f s  %6ld model evaluations  cost %.3e  converged %d\n", a.wall_s,
              a.evaluations, a.cost, a.converged);
  std::printf("  plain  (serial FD, no reuse): %7.3f s  %6ld model evaluations  cost %.3e  converged %d\n", b.wall_s,
              b.evaluations, b.cost, b.converged);
  std::printf("  ratio plain/engine: %.2fx wall time, %.2fx evaluations\n", b.wall_s / a.wall_s,
              static_cast<double>(b.evaluations) / static_cast<double>(a.evaluations));
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  return 0;
}
