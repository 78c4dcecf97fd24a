// Simulation benchmark: a rig-sized 10-node chain with the dyno's PI speed controller, one
// 20 s record at fs = 2048 Hz driven by a 20-tone multisine (5..195 Hz) on a mean torque.
// Prints the CVODE wall time per simulated second, RHS/Jacobian counts, the tolerances, the
// TTFRF (T_out / T_in at the tones, from the record's DFT) error against an rtol 1e-10 run,
// and a fixed-step explicit RK4 of (at least) equal TTFRF accuracy with the time ratio.
// Plain main (no Google Benchmark fixture): `bench_simulation_benchmark`.
#include "models/assembly.hpp"
#include "models/model_loader.hpp"
#include "models/simulation/simulator.hpp"
#include "models/units.hpp"

#include <Eigen/Dense>

#include <chrono>
#include <cmath>
#include <complex>
#include <cstdio>
#include <vector>

using namespace ttfit::models;

namespace {

const char* kRig = R"(
model: bench_rig
description: 10-node rig chain, PI-controlled absorbing dyno
nodes:
  actuator:     {inertia: 0.05 kg m^2}
  coupling_in:  {inertia: 0.01 kg m^2}
  spindle_in:   {inertia: 0.02 kg m^2}
  dut_in:       {inertia: 0.03 kg m^2}
  dut_plate:    {inertia: 0.015 kg m^2}
  dut_out:      {inertia: 0.05 kg m^2}
  spindle_out:  {inertia: 0.02 kg m^2}
  coupling_out: {inertia: 0.01 kg m^2}
  shaft_mid:    {inertia: 0.005 kg m^2}
  dyno:         {inertia: 1.2 kg m^2}
elements:
  k_ujoint_in:  {type: spring_damper, between: [actuator, coupling_in], stiffness: 3e4 Nm/rad, damping: 0.5 Nm s/rad}
  k_coupling:   {type: spring_damper, between: [coupling_in, spindle_in], stiffness: 5e4 Nm/rad, damping: 0.5 Nm s/rad}
  k_spindle_in: {type: spring_damper, between: [spindle_in, dut_in], stiffness: 4e4 Nm/rad, damping: 0.5 Nm s/rad}
  k_stage1:     {type: spring_damper, between: [dut_in, dut_plate], stiffness: 800 Nm/rad, damping: 1 Nm s/rad}
  k_stage2:     {type: spring_damper, between: [dut_plate, dut_out], stiffness: 1500 Nm/rad, damping: 1 Nm s/rad}
  k_spindle_out: {type: spring_damper, between: [dut_out, spindle_out], stiffness: 4e4 Nm/rad, damping: 0.5 Nm s/rad}
  k_coupling_out: {type: spring_damper, between: [spindle_out, coupling_out], stiffness: 5e4 Nm/rad, damping: 0.5 Nm s/rad}
  k_shaft_a:    {type: spring_damper, between: [coupling_out, shaft_mid], stiffness: 2e4 Nm/rad, damping: 0.5 Nm s/rad}
  k_shaft_b:    {type: spring_damper, between: [shaft_mid, dyno], stiffness: 2e4 Nm/rad, damping: 0.5 Nm s/rad}
  pi:           {type: pi_speed_controller, node: dyno, kp: 20 Nm s/rad, ki: 200 Nm/rad}
excitation: {node: actuator}
sensors:
  T_in:  {torque_of: k_spindle_in}
  T_out: {torque_of: k_spindle_out}
ttfrf: {output: T_out, input: T_in}
)";

constexpr double kDuration = 20.0, kFs = 2048.0, kMeanTorque = 50.0;
constexpr int kTones = 20;
double ToneHz(int k) { return 5.0 + 10.0 * k; }
double Excitation(double t) {
  double u = kMeanTorque;
  for (int k = 0; k < kTones; ++k) u += 5.0 * std::sin(2 * kPi * ToneHz(k) * t + 0.3 * k * k);
  return u;
}

std::vector<std::complex<double>> Ttfrf(const std::vector<double>& tin, const std::vector<double>& tout) {
  std::vector<std::complex<double>> h;
  for (int k = 0; k < kTones; ++k) {
    std::complex<double> a = 0, b = 0;
    const double w = 2 * kPi * ToneHz(k) / kFs;
    for (size_t i = 0; i < tin.size() - 1; ++i) {  // the last sample closes the period: drop it
      const std::complex<double> e = std::polar(1.0, -w * static_cast<double>(i));
      a += tin[i] * e;
      b += tout[i] * e;
    }
    h.push_back(b / a);
  }
  return h;
}

double MaxRelError(const std::vector<std::complex<double>>& h, const std::vector<std::complex<double>>& ref) {
  double e = 0;
  for (size_t k = 0; k < h.size(); ++k) e = std::max(e, std::abs(h[k] - ref[k]) / std::abs(ref[k]));
  return e;
}

double Seconds(std::chrono::steady_clock::time_point a) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - a).count();
}

struct Run {
  SimulationResult r;
  double wall_s;
};

Run RunCvode(const Assembly& a, const std::vector<double>& times, double rtol) {
  SimulationOptions o;
  o.rtol = rtol;
  o.atol_angle = std::min(1e-9, rtol * 1e-2);
  o.atol_speed = std::min(1e-7, rtol);
  o.atol_state = o.atol_angle;
  Simulator sim(a, o);
  const auto t0 = std::chrono::steady_clock::now();
  SimulationResult r = sim.Run(times, {"T_in", "T_out"}, Excitation);
  return {std::move(r), Seconds(t0)};
}

// Fixed-step classical RK4 on the same equations; `sub` steps per output interval.
Run RunRk4(const Assembly& a, const std::vector<double>& times, int sub) {
  const int n = a.nq(), nz = a.nz(), N = 2 * n + nz;
  const Eigen::MatrixXd Minv = a.constant_mass().llt().solve(Eigen::MatrixXd::Identity(n, n));
  Eigen::VectorXd fq(n), zd(nz);
  long rhs = 0;
  auto f = [&](double t, const Eigen::VectorXd& x, Eigen::VectorXd& xd) {
    a.ComputeForces(t, x.data(), x.data() + n, x.data() + 2 * n, Excitation(t), fq, zd);
    xd.head(n) = x.segment(n, n);
    xd.segment(n, n).noalias() = Minv * fq;
    xd.tail(nz) = zd;
    ++rhs;
  };
  Eigen::VectorXd x(N), k1(N), k2(N), k3(N), k4(N), tmp(N);
  x << a.q0(), Eigen::VectorXd::Zero(n), a.z0();
  Run out;
  out.r.names = {"T_in", "T_out"};
  out.r.values.assign(2, {});
  const auto t0 = std::chrono::steady_clock::now();
  const double h = 1.0 / (kFs * sub);
  double t = 0;
  for (size_t i = 0; i < times.size(); ++i) {
    if (i > 0) {
      for (int s = 0; s < sub; ++s) {
        f(t, x, k1);
        tmp = x + 0.5 * h * k1;
        f(t + 0.5 * h, tmp, k2);
        tmp = x + 0.5 * h * k2;
        f(t + 0.5 * h, tmp, k3);
        tmp = x + h * k3;
        f(t + h, tmp, k4);
        x += (h / 6) * (k1 + 2 * k2 + 2 * k3 + k4);
        t = times[i - 1] + (s + 1) * h;
      }
      t = times[i];
    }
    out.r.time_s.push_back(t);
    for (int k = 0; k < 2; ++k) out.r.values[static_cast<size_t>(k)].push_back(a.SensorValue(k, t, x.data(), x.data() + n, x.data() + 2 * n));
  }
  out.wall_s = Seconds(t0);
  out.r.rhs_evaluations = rhs;
  out.r.steps = rhs / 4;
  return out;
}

}  // namespace

int main() {
  const Model m = LoadModelFromString(kRig, "bench_rig.yaml");
  const Assembly a(*m.network, m.parameters.values(), OperatingPoint{1500 * kRpmToRadPerS, kMeanTorque, 5.0});
  std::vector<double> times;
  const long ns = static_cast<long>(kDuration * kFs);
  for (long i = 0; i <= ns; ++i) times.push_back(static_cast<double>(i) / kFs);
  std::printf("rig: %d nodes, %d states; record %.0f s at %.0f Hz (%zu samples), %d tones %.0f..%.0f Hz\n",
              m.network->num_nodes(), 2 * a.nq() + a.nz(), kDuration, kFs, times.size(), kTones, ToneHz(0), ToneHz(kTones - 1));

  const Run ref = RunCvode(a, times, 1e-10);
  const auto h_ref = Ttfrf(ref.r.values[0], ref.r.values[1]);
  std::printf("reference rtol 1e-10: %.1f ms, %ld steps\n", 1e3 * ref.wall_s, ref.r.steps);

  double cvode_err = 0, cvode_wall = 0;
  for (double rtol : {1e-5, 1e-6, 1e-7, 1e-8}) {
    Run best{};
    best.wall_s = 1e30;
    for (int rep = 0; rep < 3; ++rep) {  // best of 3 (shared machine)
      Run r = RunCvode(a, times, rtol);
      if (r.wall_s < best.wall_s) best = std::move(r);
    }
    const double err = MaxRelError(Ttfrf(best.r.values[0], best.r.values[1]), h_ref);
    std::printf("CVODE BDF rtol %.0e (atol angle %.0e, speed %.0e): %.2f ms total, %.2f ms per simulated s; steps %ld, RHS %ld, "
                "Jacobians %ld; TTFRF max rel. error vs 1e-10: %.2e\n",
                rtol, std::min(1e-9, rtol * 1e-2), std::min(1e-7, rtol), 1e3 * best.wall_s, 1e3 * best.wall_s / kDuration,
                best.r.steps, best.r.rhs_evaluations, best.r.jacobian_evaluations, err);
    if (rtol == 1e-6) cvode_err = err, cvode_wall = best.wall_s;
  }
  // RK4: the coarsest fixed step (a divisor of the output interval) at least as accurate as CVODE rtol 1e-6.
  for (int sub = 1; sub <= 64; sub *= 2) {
    const Run r = RunRk4(a, times, sub);
    const double err = MaxRelError(Ttfrf(r.r.values[0], r.r.values[1]), h_ref);
    const bool ok = std::isfinite(err) && err <= cvode_err;
    std::printf("RK4 h = 1/(%d*fs) = %.3g s: %.2f ms, RHS %ld, TTFRF max rel. error %.2e%s\n", sub, 1.0 / (kFs * sub),
                1e3 * r.wall_s, r.r.rhs_evaluations, err, ok ? "  <- equal accuracy" : "");
    if (ok) {
      std::printf("RK4 / CVODE(rtol 1e-6) wall-time ratio at equal TTFRF accuracy: %.2f\n", r.wall_s / cvode_wall);
      break;
    }
  }
  return 0;
}
