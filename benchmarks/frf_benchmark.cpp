// TTFRF of a rig-sized 10-node chain at 1000 frequencies: the Hessenberg fast path (one
// reduction of A, then O(n^2) per frequency) against a dense complex LU solve per frequency,
// timed in the same run. Prints both times and the ratio.
#include "benchmarks/bench_timing.hpp"
#include "models/assembly.hpp"
#include "models/linear.hpp"
#include "models/model_loader.hpp"

#include <fmt/core.h>

#include <string>

namespace {

std::string ChainYaml(int n) {
  std::string y = "model: chain10\nnodes:\n";
  for (int i = 0; i < n; ++i) y += fmt::format("  n{}: {{inertia: {} kg m^2}}\n", i, 0.02 + 0.01 * (i % 4));
  y += "elements:\n";
  for (int i = 0; i + 1 < n; ++i) {
    y += fmt::format("  k{}: {{type: spring_damper, between: [n{}, n{}], stiffness: {} Nm/rad, damping: 0.5 Nm s/rad}}\n", i, i,
                     i + 1, 5000 + 2000 * (i % 3));
  }
  y += fmt::format("  dyno: {{type: pi_speed_controller, node: n{}, kp: 8 Nm s/rad, ki: 80 Nm/rad}}\n", n - 1);
  y += "excitation: {node: n0}\nsensors:\n  T_in: {torque_of: k1}\n  T_out: {torque_of: k7}\n";
  return y;
}

}  // namespace

int main() {
  using namespace ttfit::models;
  const Model m = LoadModelFromString(ChainYaml(10), "chain10.yaml");
  const Assembly a(*m.network, m.parameters.values(), {1500 * kRpmToRadPerS, 150, 10});
  const StateSpace ss = ComputeStateSpace(a);
  const auto f = LinearFrequencies(0.1, 200, 1000);
  volatile double sink = 0;
  const int reps = 50;
  const double t_fast = ttfit::bench::TimeIt(reps, [&] { sink = sink + ComputeFrequencyResponse(ss, f).cwiseAbs().sum(); });
  const double t_direct = ttfit::bench::TimeIt(reps, [&] { sink = sink + ComputeFrequencyResponseDirect(ss, f).cwiseAbs().sum(); });
  const double t_full = ttfit::bench::TimeIt(reps, [&] { sink = sink + ComputeTtfrf(a, f).magnitude[0]; });
  const double err = (ComputeFrequencyResponse(ss, f) - ComputeFrequencyResponseDirect(ss, f)).cwiseAbs().maxCoeff();
  fmt::print("frf_benchmark: 10-node chain + PI controller, {} states, {} outputs, {} frequencies\n", ss.A.rows(), ss.C.rows(),
             f.size());
  fmt::print("  direct complex LU per frequency : {:8.3f} ms\n", 1e3 * t_direct);
  fmt::print("  Hessenberg fast path             : {:8.3f} ms\n", 1e3 * t_fast);
  fmt::print("  ratio direct / fast              : {:8.2f}x\n", t_direct / t_fast);
  fmt::print("  whole TTFRF (linearise + FRF)    : {:8.3f} ms\n", 1e3 * t_full);
  fmt::print("  max |difference| fast vs direct  : {:.3g}\n", err);
  return 0;
}
