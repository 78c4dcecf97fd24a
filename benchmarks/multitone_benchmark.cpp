// Multi-tone linear TTFRF on the tri-tone campaign (configs/campaigns/tritone_td_locked): one
// point evaluation (75 tones in 25 records at the truth) by the single-tone describing
// function, by the multi-tone form (multiple-input describing function plus harmonic balance),
// and by the multi-tone form started from a nearby point's state (a fit's finite-difference
// column), timed in the same run, with their ratios to the single-tone form; one call of the multiple-input describing function
// itself; and the wall time of the campaign's linear fit (calibrate_effects.yaml).
#include "benchmarks/bench_timing.hpp"
#include "estimation/calibration/calibration.hpp"
#include "estimation/data/dataset.hpp"
#include "estimation/signal/test_plan.hpp"
#include "estimation/virtual_test/virtual_test.hpp"
#include "models/assembly.hpp"
#include "models/describing.hpp"
#include "models/linear.hpp"
#include "models/model_loader.hpp"
#include "models/units.hpp"

#include <fmt/core.h>

#include <complex>
#include <string>
#include <vector>

int main() {
  using namespace ttfit;
  const std::string dir = std::string(TTFIT_SOURCE_DIR) + "/configs/campaigns/tritone_td_locked/";
  const models::Model m = models::LoadModel(dir + "truth.yaml");
  const signal::TestPlan plan = signal::LoadTestPlan(dir + "plan.yaml");
  fmt::print("multitone_benchmark: tritone_td_locked truth, {} tones in {} records per point\n", plan.frequencies_Hz.size(),
             plan.records.size());
  volatile double sink = 0;
  for (size_t p = 0; p < plan.points.size(); ++p) {
    const auto& pt = plan.points[p];
    const models::Assembly a(*m.network, m.parameters.values(), {pt.speed_rpm * models::kRpmToRadPerS, pt.mean_torque_Nm,
                                                                  pt.amplitude_Nm});
    const std::vector<models::ToneRecord> recs = estimation::PlanToneRecords(plan, p);
    const double t1 = bench::TimeIt(20, [&] { sink = sink + models::ComputeTtfrf(a, plan.frequencies_Hz).magnitude[0]; });
    const double t3 = bench::TimeIt(3, [&] { sink = sink + models::ComputeTtfrf(a, plan.frequencies_Hz, recs).magnitude[0]; });
    // A finite-difference column of a fit: the stiffness a relative 1e-6 away, started from the
    // state the base point solved (models::MultiToneState).
    models::MultiToneState base;
    (void)models::ComputeTtfrf(a, plan.frequencies_Hz, recs, nullptr, &base);
    std::vector<double> p1 = m.parameters.values();
    p1[static_cast<size_t>(m.parameters.Index("damper.stiffness"))] *= 1 + 1e-6;
    const models::Assembly a1(*m.network, p1, a.operating_point());
    const double tw = bench::TimeIt(3, [&] {
      sink = sink + models::ComputeTtfrf(a1, plan.frequencies_Hz, recs, &base, nullptr).magnitude[0];
    });
    fmt::print("  {:8} single-tone {:8.2f} ms   multi-tone {:8.2f} ms ({:6.1f}x)   multi-tone column from its base {:8.2f} ms "
               "({:6.1f}x)\n", pt.label, 1e3 * t1, 1e3 * t3, t3 / t1, 1e3 * tw, tw / t1);
  }
  // One multiple-input describing function of three tones (harmonics 20, 90, 180) at a few
  // amplitudes (|v| / w_s from 0.3 to 100).
  for (double A : {0.3, 3.0, 10.0, 100.0}) {
    const std::vector<int> n = {20, 90, 180};
    const std::vector<std::complex<double>> Z = {std::polar(A, 0.3), std::polar(0.1 * A, 1.1), std::polar(0.03 * A, 2.0)};
    std::vector<std::complex<double>> phi(3);
    const double t = bench::TimeIt(200, [&] {
      models::TanhToneCoefficients(n, Z, 1.0, phi);
      sink = sink + phi[0].real();
    });
    fmt::print("  describing function, 3 tones, |v|/w_s = {:5g}: {:8.1f} us\n", A, 1e6 * t);
  }
  // The campaign's linear fit (3 starts, 2 threads, as shipped).
  calibration::CalibConfig c = calibration::LoadCalibConfig(dir + "calibrate_effects.yaml");
  c.solver.progress = false;
  const calibration::Problem problem(c, models::LoadModel(c.model_path), data::ReadDataset(c.dataset_path));
  const calibration::FitResult r = calibration::RunFit(problem);
  fmt::print("  linear multi-tone fit (calibrate_effects.yaml): {:.1f} s wall, {} evaluations, rms {:.4f} dB\n", r.wall_s,
             r.evaluations, r.rms_error_db);
  return 0;
}
