// The simulator's tolerances (issue 17; models/simulation/simulator.hpp, "Tolerances"), on every
// shipped campaign's truth model at its plan's first point:
//  free  CVODE BDF from the steady state through 1 s of the first record's excitation, every
//        sensor at the plan's fs: the worst change of a sensor, in units of its range, when rtol
//        (and with it every absolute tolerance) is halved, and the wall time, at the free
//        simulation's default rtol 1e-10 and at the old default (rtol 1e-7 with 1e-9 rad and
//        1e-7 rad/s); the ratio printed is the default's time over the old default's.
//  record the virtual test of the whole point (its periodic search, its integrator: fixed-step
//        RK4 or BDF by Integrator::Auto) at the records' rtol 1e-7 and halved: the worst change
//        of the complex TTFRF at a tone, over the point's largest |H| and over that tone's |H|,
//        with the records started at their periodic state and those that settled.
// Plain main: `bench_tolerance_benchmark [--quick]` (--quick: the free part only).
#include "benchmarks/bench_timing.hpp"
#include "estimation/virtual_test/virtual_test.hpp"
#include "tests/estimation/virtual_test/halving.hpp"

#include <algorithm>
#include <cmath>
#include <complex>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <numbers>
#include <string>
#include <vector>

using namespace ttfit;
namespace fs = std::filesystem;

namespace {

std::complex<double> Complex(const data::MeasuredPoint& p, size_t i) {
  return std::polar(p.ttfrf[i], p.phase_deg[i] * std::numbers::pi / 180);
}

}  // namespace

int main(int argc, char** argv) {
  std::setvbuf(stdout, nullptr, _IOLBF, 0);
  const bool quick = argc > 1 && std::strcmp(argv[1], "--quick") == 0;
  const std::vector<fs::path> dirs = halving::ShippedCampaigns(TTFIT_SOURCE_DIR);

  std::printf("free simulation, BDF, 1 s of the first record from the steady state\n");
  std::printf("%-22s %12s %10s %12s %10s %7s\n", "campaign", "halving@1e-10", "time", "halving@1e-7", "time", "ratio");
  for (const auto& dir : dirs) {
    const halving::FirstRecord rec(dir);
    models::SimulationOptions now;
    now.integrator = models::Integrator::Bdf;
    const models::SimulationOptions old = halving::OldDefaults(now);
    double row[4];
    int c = 0;
    for (const models::SimulationOptions& o : {now, old}) {
      models::SimulationResult r;
      const double s = bench::TimeIt(quick ? 1 : 3, [&] { r = rec.Run(o); });
      row[c++] = halving::WorstRelativeChange(r, rec.Run(halving::Halved(o)), nullptr);
      row[c++] = s;
    }
    std::printf("%-22s %12.2e %8.1f ms %12.2e %8.1f ms %7.2f\n", dir.filename().c_str(), row[0], 1e3 * row[1], row[2], 1e3 * row[3],
                row[1] / row[3]);
  }
  if (quick) return 0;

  std::printf("\nvirtual test of the first point, records at rtol 1e-7 and halved\n");
  std::printf("%-22s %6s %14s %14s %9s %8s %8s\n", "campaign", "tones", "|dH|/max|H|", "max |dH|/|H|", "periodic", "settled",
              "time");
  for (const auto& dir : dirs) {
    const halving::FirstRecord rec(dir);
    const models::Model& m = rec.model;
    const signal::TestPlan& plan = rec.plan;
    estimation::VirtualTestOptions o;
    estimation::PointInfo info;
    const bench::Stopwatch sw;
    const data::MeasuredPoint a = estimation::SimulateDatasetPoint(m, m.parameters.values(), plan, 0, o, &info);
    const double s = sw.Seconds();
    o.simulation.rtol /= 2;
    const data::MeasuredPoint b = estimation::SimulateDatasetPoint(m, m.parameters.values(), plan, 0, o);
    const double hmax = *std::max_element(a.ttfrf.begin(), a.ttfrf.end());
    double of_max = 0, of_tone = 0;
    for (size_t i = 0; i < a.ttfrf.size(); ++i) {
      const double d = std::abs(Complex(a, i) - Complex(b, i));
      of_max = std::max(of_max, d / hmax);
      of_tone = std::max(of_tone, d / a.ttfrf[i]);
    }
    std::printf("%-22s %6zu %14.2e %14.2e %9d %8d %6.1f s\n", dir.filename().c_str(), a.ttfrf.size(), of_max, of_tone,
                info.periodic_records, info.settled_records, s);
  }
  return 0;
}
