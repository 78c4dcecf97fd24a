// Simulation benchmark (issue 3): the locked one-stage damper in the full rig
// (configs/campaigns/one_stage_td_locked/truth.yaml: 6 nodes, tanh friction with a speed table,
// structural and ATF damping, PI dyno controller; 13 states) measured with its plan
// (configs/campaigns/one_stage_td_locked/plan.yaml, stepped sine, 3 s settle).
//
// 1. One record of 20 s at fs = 2048 Hz at 2000 rpm (the most friction: 4 Nm) with the tone at
//    the damper resonance: wall time per simulated second, RHS and Jacobian evaluations, for
//    the reference (CVODE BDF rtol 1e-10 with absolute tolerances scaled to the perturbation
//    coordinates), the old default (BDF rtol 1e-7), BDF at looser tolerances, and the virtual
//    test's default (Integrator::Auto -> fixed-step RK4 at the spectral-radius step); TTFRF
//    (lab chain: Hann, df 0.2 Hz, H2) error against the reference.
// 2. A plain explicit integrator in the same run: textbook RK4 on Assembly::ComputeForces at the
//    coarsest step h = 1/(k fs) of equal TTFRF accuracy, with the wall-time ratio.
// 3. The whole campaign of the plan (4 speeds x 62 records) on 2 threads, by the settle path
//    (13 s per record) and from each record's periodic steady state (the default), with the
//    wall-time ratio, and both TTFRF errors against rtol 1e-10 on a subset of the tones
//    (every point, 17 of the 62 tones; the full reference takes minutes).
// Plain main: `bench_simulation_benchmark [--quick]`.
#include "estimation/signal/test_plan.hpp"
#include "estimation/virtual_test/virtual_test.hpp"
#include "models/assembly.hpp"
#include "models/model_loader.hpp"
#include "models/simulation/simulator.hpp"
#include "models/units.hpp"

#include <Eigen/Dense>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

using namespace ttfit;
using models::Integrator;
using models::SimulationOptions;

namespace {

double Seconds(std::chrono::steady_clock::time_point a) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - a).count();
}

SimulationOptions Bdf(double rtol, double atol_angle, double atol_speed) {
  SimulationOptions o;
  o.integrator = Integrator::Bdf;
  o.rtol = rtol;
  o.atol_angle = atol_angle;
  o.atol_speed = atol_speed;
  o.atol_state = atol_angle;
  return o;
}
SimulationOptions Reference() { return Bdf(1e-10, 1e-14, 1e-12); }

struct Cmp {
  double mag = 0, phase_deg = 0;
};
Cmp Compare(const data::Dataset& d, const data::Dataset& ref) {
  Cmp c;
  for (size_t p = 0; p < d.points.size(); ++p) {
    const auto& a = d.points[p];
    const auto& b = ref.points[p];
    for (size_t k = 0; k < a.ttfrf.size(); ++k) {
      c.mag = std::max(c.mag, std::abs(a.ttfrf[k] / b.ttfrf[k] - 1));
      if (!a.phase_deg.empty()) c.phase_deg = std::max(c.phase_deg, std::abs(a.phase_deg[k] - b.phase_deg[k]));
    }
  }
  return c;
}

estimation::VirtualTestResult Campaign(const models::Model& m, const signal::TestPlan& plan, const SimulationOptions& so,
                                       unsigned threads, bool periodic = false) {
  estimation::VirtualTestOptions vo;
  vo.periodic = periodic;
  vo.simulation = so;
  vo.threads = threads;
  vo.simulator = estimation::CvodeSimulatorFactory();
  return estimation::RunVirtualTest(m, plan, vo);
}

// The one-record plan: point `pt`, tone nearest f, record 20 s.
signal::TestPlan OneRecord(signal::TestPlan plan, size_t pt, double f) {
  plan.record_s = 20;
  plan.points = {plan.points[pt]};
  auto best = plan.records.front();
  for (const auto& r : plan.records)
    if (std::abs(r.tones_Hz[0] - f) < std::abs(best.tones_Hz[0] - f)) best = r;
  plan.records = {best};
  plan.frequencies_Hz = best.tones_Hz;
  return plan;
}

// Textbook RK4 on the public Assembly API (ComputeForces + M^-1), fixed step 1/(sub fs).
struct PlainRun {
  std::vector<double> t_in, t_out;
  long rhs = 0;
  double wall_s = 0;
};
PlainRun PlainRk4(const models::Assembly& a, const signal::TestPlan& plan, double settle, int sub) {
  const signal::MultiSine exc = signal::RecordExcitation(plan, 0, 0);
  const int n = a.nq(), nz = a.nz(), N = 2 * n + nz;
  const Eigen::MatrixXd Minv = a.constant_mass().llt().solve(Eigen::MatrixXd::Identity(n, n));
  Eigen::VectorXd fq(n), zd(nz);
  PlainRun out;
  auto f = [&](double t, const Eigen::VectorXd& x, Eigen::VectorXd& xd) {
    a.ComputeForces(t, x.data(), x.data() + n, x.data() + 2 * n, exc.Evaluate(t - settle), fq, zd);
    xd.head(n) = x.segment(n, n);
    xd.segment(n, n).noalias() = Minv * fq;
    xd.tail(nz) = zd;
    ++out.rhs;
  };
  Eigen::VectorXd x(N), k1(N), k2(N), k3(N), k4(N), tmp(N);
  x << a.q0(), Eigen::VectorXd::Zero(n), a.z0();
  const auto t0 = std::chrono::steady_clock::now();
  const size_t ns = plan.RecordSamples();
  const double dt = 1.0 / plan.fs_Hz;
  const long m_settle = static_cast<long>(std::ceil(settle / dt)) * sub;
  double t = 0;
  auto advance = [&](double h) {
    f(t, x, k1);
    tmp = x + 0.5 * h * k1;
    f(t + 0.5 * h, tmp, k2);
    tmp = x + 0.5 * h * k2;
    f(t + 0.5 * h, tmp, k3);
    tmp = x + h * k3;
    f(t + h, tmp, k4);
    x += (h / 6) * (k1 + 2 * k2 + 2 * k3 + k4);
    t += h;
  };
  for (long s = 0; s < m_settle; ++s) advance(settle / static_cast<double>(m_settle));
  t = settle;
  for (size_t i = 0; i < ns; ++i) {
    if (i > 0) {
      for (int s = 0; s < sub; ++s) advance(dt / sub);
      t = settle + static_cast<double>(i) * dt;
    }
    out.t_in.push_back(a.SensorValue(*a.network().FindSensor("T_in"), t, x.data(), x.data() + n, x.data() + 2 * n));
    out.t_out.push_back(a.SensorValue(*a.network().FindSensor("T_out"), t, x.data(), x.data() + n, x.data() + 2 * n));
  }
  out.wall_s = Seconds(t0);
  return out;
}

double Load1() {
  std::ifstream f("/proc/loadavg");
  double l = 0;
  f >> l;
  return l;
}

}  // namespace

int main(int argc, char** argv) {
  std::setvbuf(stdout, nullptr, _IOLBF, 0);
  const bool quick = argc > 1 && std::strcmp(argv[1], "--quick") == 0;
  const std::string dir = std::string(TTFIT_SOURCE_DIR) + "/configs/campaigns/one_stage_td_locked/";
  const models::Model model = models::LoadModel(dir + "truth.yaml");
  const signal::TestPlan plan = signal::LoadTestPlan(dir + "plan.yaml");
  const int reps = quick ? 1 : 3;
  std::printf("load average (1 min) at start: %.2f (2-core machine shared with other builds; best of %d)\n", Load1(), reps);

  // ---- 1. one record -------------------------------------------------------------------
  const signal::TestPlan rec = OneRecord(plan, 3, 10.4);
  const auto& op = rec.points[0];
  const models::Assembly a(*model.network, model.parameters.values(),
                           models::OperatingPoint{op.speed_rpm * models::kRpmToRadPerS, op.mean_torque_Nm, op.amplitude_Nm});
  const double settle = estimation::RequiredSettle_s(a, rec, {});
  const double sim_s = settle + rec.record_s;
  std::printf("record: %s, %d nodes, %d states, tone %.1f Hz, settle %.2f s + record %.0f s at fs %.0f Hz (%zu samples)\n",
              op.label.c_str(), model.network->num_nodes(), 2 * a.nq() + a.nz(), rec.records[0].tones_Hz[0], settle, rec.record_s,
              rec.fs_Hz, rec.RecordSamples());

  struct Config {
    const char* name;
    SimulationOptions so;
  };
  SimulationOptions autoo = estimation::VirtualTestOptions{}.simulation;  // the virtual test's default (Integrator::Default -> Auto)
  const std::vector<Config> configs = {
      {"CVODE BDF rtol 1e-10, atol 1e-14 rad / 1e-12 rad/s (reference)", Reference()},
      {"CVODE BDF rtol 1e-7, atol 1e-9 rad / 1e-7 rad/s (old default)", Bdf(1e-7, 1e-9, 1e-7)},
      {"CVODE BDF rtol 1e-5, atol 1e-8 rad / 1e-6 rad/s", Bdf(1e-5, 1e-8, 1e-6)},
      {"CVODE BDF rtol 1e-4, atol 1e-7 rad / 1e-5 rad/s", Bdf(1e-4, 1e-7, 1e-5)},
      {"default: Auto -> fixed-step RK4, h <= 1.5/rho, 0.2/(2 pi f_max)", autoo},
  };
  data::Dataset ref;
  double fast_wall = 0, fast_err = 0, fast_int = 0;
  for (size_t c = 0; c < configs.size(); ++c) {
    double best = 1e30;
    estimation::VirtualTestResult r;
    for (int k = 0; k < (c == 0 ? 1 : reps); ++k) {
      auto x = Campaign(model, rec, configs[c].so, 1);
      if (x.wall_time_s < best) best = x.wall_time_s, r = std::move(x);
    }
    // Counters from a direct run of the same record.
    models::SimulationOptions so = configs[c].so;
    if (so.integrator == Integrator::Default) so.integrator = Integrator::Auto;
    so.fixed_step_max_s = 0.2 / (2 * models::kPi * rec.records[0].tones_Hz[0]);
    models::Simulator sim(a, so);
    const signal::MultiSine exc = signal::RecordExcitation(rec, 0, 0);
    std::vector<double> times;
    for (size_t i = 0; i < rec.RecordSamples(); ++i) times.push_back(settle + static_cast<double>(i) / rec.fs_Hz);
    const auto t0 = std::chrono::steady_clock::now();
    const auto sr = sim.Run(times, {"T_in", "T_out", "S_in", "S_out"}, [&](double t) { return exc.Evaluate(t - settle); });
    const double sim_wall = Seconds(t0);
    if (c == 0) ref = r.dataset;
    const Cmp e = Compare(r.dataset, ref);
    std::printf("  %-66s record %7.1f ms (%6.2f ms per simulated s; integration alone %6.1f ms); steps %6ld, RHS %7ld, "
                "Jacobians %5ld; TTFRF |H| err %.1e, phase err %.1e deg\n",
                configs[c].name, 1e3 * best, 1e3 * best / sim_s, 1e3 * sim_wall, sr.steps, sr.rhs_evaluations,
                sr.jacobian_evaluations, e.mag, e.phase_deg);
    if (c + 1 == configs.size()) fast_wall = best, fast_err = e.mag, fast_int = sim_wall;
  }

  // ---- 2. plain explicit RK4 of equal accuracy ---------------------------------------------
  {
    const double H_ref = ref.points[0].ttfrf[0];
    for (int sub = 1; sub <= 8; sub *= 2) {
      double best = 1e30;
      PlainRun pr;
      for (int k = 0; k < reps; ++k) {
        PlainRun x = PlainRk4(a, rec, settle, sub);
        if (x.wall_s < best) best = x.wall_s, pr = std::move(x);
      }
      // Same processing chain as the virtual test.
      data::MeasuredPoint mp;
      data::RawRecord raw;
      raw.name = "1";
      raw.fs_Hz = rec.fs_Hz;
      raw.tones_Hz = rec.records[0].tones_Hz;
      raw.phases_deg = rec.records[0].phases_deg;
      raw.t_in_Nm = pr.t_in;
      raw.t_out_Nm = pr.t_out;
      mp.records.push_back(raw);
      data::ProcessRecords(mp, rec.spectral);
      const double err = std::abs(mp.ttfrf[0] / H_ref - 1);
      const bool ok = std::isfinite(err) && err <= std::max(fast_err, 1e-4) * 1.0001;
      std::printf("  plain RK4 on Assembly::ComputeForces, h = 1/(%d fs): integration %.1f ms, RHS %ld, TTFRF err %.1e%s\n", sub,
                  1e3 * best, pr.rhs, err, ok ? "  <- equal accuracy" : "");
      if (ok) {
        std::printf("  plain explicit / default integration wall-time ratio at equal accuracy: %.2f (default record incl. "
                    "settle analysis and processing: %.1f ms)\n",
                    best / fast_int, 1e3 * fast_wall);
        break;
      }
    }
  }

  // ---- 3. the whole campaign: the settle path (the code before periodic steady states) and
  // the periodic steady state (the default), in the same run ----------------------------------
  {
    double best = 1e30, best_p = 1e30;
    estimation::VirtualTestResult r, rp;
    for (int k = 0; k < reps; ++k) {
      auto x = Campaign(model, plan, autoo, 2, false);
      if (x.wall_time_s < best) best = x.wall_time_s, r = std::move(x);
      auto y = Campaign(model, plan, autoo, 2, true);
      if (y.wall_time_s < best_p) best_p = y.wall_time_s, rp = std::move(y);
    }
    double simulated = 0;
    size_t records = 0;
    long periodic = 0, periods = 0;
    for (size_t p = 0; p < plan.points.size(); ++p) {
      records += plan.RecordsAt(p).size();
      simulated += plan.RecordsAt(p).size() * (r.points[p].settle_s + plan.record_s);
      periodic += rp.points[p].periodic_records;
      periods += rp.points[p].periods;
    }
    std::printf("campaign %s: %zu points, %zu records, %.0f simulated s; settle path on 2 threads: %.2f s "
                "(%.2f ms per simulated s per core), RHS %ld; load average %.2f\n",
                plan.name.c_str(), plan.points.size(), records, simulated, best, 2e3 * best / simulated, r.rhs_evaluations, Load1());
    std::printf("campaign %s, periodic steady state (default): %.2f s, RHS %ld; %ld of %zu records periodic in %ld periods "
                "(%.1f per record); settle / periodic wall-time ratio %.2f\n",
                plan.name.c_str(), best_p, rp.rhs_evaluations, periodic, records, periods,
                periodic ? static_cast<double>(periods) / static_cast<double>(periodic) : 0.0, best / best_p);
    // Accuracy on a subset of the tones against the reference (the settle path at rtol 1e-10).
    signal::TestPlan sub = plan;
    sub.records.clear();
    for (size_t i = 0; i < plan.records.size(); i += quick ? 12 : 4) sub.records.push_back(plan.records[i]);
    sub.records.push_back(plan.records.back());
    sub.frequencies_Hz.clear();
    for (const auto& rr : sub.records) sub.frequencies_Hz.push_back(rr.tones_Hz[0]);
    const auto t0 = std::chrono::steady_clock::now();
    const auto fast = Campaign(model, sub, autoo, 2, false);
    const double tf = Seconds(t0);
    const auto tp0 = std::chrono::steady_clock::now();
    const auto fastp = Campaign(model, sub, autoo, 2, true);
    const double tp = Seconds(tp0);
    const auto t1 = std::chrono::steady_clock::now();
    const auto slow = Campaign(model, sub, Reference(), 2, false);
    const double ts = Seconds(t1);
    const Cmp e = Compare(fast.dataset, slow.dataset);
    const Cmp ep = Compare(fastp.dataset, slow.dataset);
    std::printf("campaign subset (%zu tones x %zu points): settle path %.2f s, periodic %.2f s, reference rtol 1e-10 %.2f s; "
                "max TTFRF |H| err settle %.2e, periodic %.2e (limit 1e-3), phase err %.2e / %.2e deg\n",
                sub.records.size(), plan.points.size(), tf, tp, ts, e.mag, ep.mag, e.phase_deg, ep.phase_deg);
  }
  std::printf("load average (1 min) at end: %.2f\n", Load1());
  return 0;
}
