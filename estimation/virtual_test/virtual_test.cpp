// Virtual test: plan -> time simulation per record -> lab processing -> MeasuredPoint.
#include "estimation/virtual_test/virtual_test.hpp"

#include "common/parallel_for.hpp"
#include "estimation/signal/frf.hpp"
#include "models/assembly.hpp"
#include "models/linear.hpp"
#include "models/units.hpp"

#include <fmt/core.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <mutex>
#include <stdexcept>
#include <thread>

namespace ttfit::estimation {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kRadPerSToRpm = 60.0 / (2.0 * kPi);
// Modes lighter than this are resonances a periodic search keeps away from (RecordResponse).
constexpr double kLightDamping = 0.01;

models::OperatingPoint ToModelPoint(const signal::OperatingPoint& p) {
  models::OperatingPoint op;
  op.speed_rad_s = p.speed_rpm / kRadPerSToRpm;
  op.mean_torque_Nm = p.mean_torque_Nm;
  op.amplitude_Nm = p.amplitude_Nm;
  op.clutch_open = p.clutch == "open";
  return op;
}

// Which model signals feed the four rig channels.
struct ChannelMap {
  std::string t_in;    // sensor name, or "" = the excitation torque itself
  std::string t_out;
  std::string s_in, s_out;  // "" = absent (both or none)
};

ChannelMap MapChannels(const models::Network& net) {
  ChannelMap m;
  m.t_out = net.ttfrf_output;
  if (!net.ttfrf_input.empty() && net.FindSensor(net.ttfrf_input)) m.t_in = net.ttfrf_input;
  auto speed = [&](const char* n) {
    auto s = net.FindSensor(n);
    return s && net.sensors[static_cast<size_t>(*s)].kind == models::Sensor::Kind::Speed;
  };
  if (speed("S_in") && speed("S_out")) {
    m.s_in = "S_in";
    m.s_out = "S_out";
  }
  return m;
}

SimulatorFactory ResolveFactory(const VirtualTestOptions& o) {
  return o.simulator ? o.simulator : CvodeSimulatorFactory();
}

// RequiredSettle_s, and when `resonances` is given, the point's lightly damped modes (fn Hz,
// zeta) from the same modal analysis (the periodic search keeps away from them).
double SettleTime(const models::Assembly& assembly, const signal::TestPlan& plan, const VirtualTestOptions& options,
                  PointInfo* info, std::vector<std::pair<double, double>>* resonances) {
  double settle = plan.settle_s;
  double tau = 0;
  if (options.auto_settle || resonances) {
    try {
      const auto modes = models::ComputeModes(models::ComputeStateSpace(assembly));
      if (resonances) {
        for (const auto& m : modes) {
          if (m.kind == "oscillatory" && m.zeta < kLightDamping) resonances->emplace_back(m.fn_Hz, m.zeta);
        }
      }
      // Only modes that can leak into a tone matter: a start-up transient of a mode more than
      // five bins from every tone (an undamped rig mode far above the band) is invisible to
      // the windowed tone extraction, and waiting for it to decay would be wasted time.
      const double reach_Hz = 5.0 * plan.spectral.df_Hz;
      for (const auto& m : modes) {
        if (!options.auto_settle || m.kind == "rigid") continue;
        bool near_tone = m.kind == "real";
        for (double f : plan.frequencies_Hz) near_tone = near_tone || std::abs(f - m.fn_Hz) <= reach_Hz;
        if (!near_tone) continue;
        const double re = std::abs(m.eigenvalue.real());
        if (re > 0) tau = std::max(tau, 1.0 / re);
      }
    } catch (const std::exception&) {
      tau = 0;  // no linearisation: the plan's settle time is used as given (and no resonance is known)
    }
    if (options.auto_settle) {
      settle = std::max(settle, std::min(options.max_settle_s, std::log(1.0 / options.settle_tolerance) * tau));
    }
  }
  if (info) {
    info->settle_s = settle;
    info->slowest_tau_s = tau;
  }
  return settle;
}

struct PointJob {
  const signal::OperatingPoint* plan_point = nullptr;
  std::unique_ptr<models::Assembly> assembly;
  // With an engaged stick-slip clutch (Assembly::holds_clutches): the assembly the simulator
  // integrates, the clutch free to slip (models::Simulator::assembly()); its states are the
  // periodic search's.
  std::unique_ptr<models::Assembly> free_assembly;
  const models::Assembly& simulated() const { return free_assembly ? *free_assembly : *assembly; }
  std::vector<signal::PlanRecord> records;
  double settle_s = 0;
  std::vector<double> own_frequencies_Hz;  // the elements' own time signals (speed-source tones)
  std::vector<double> atol;                // error weights of the periodic search (per state)
  Eigen::MatrixXd neutral;                 // state directions no force depends on
  std::string no_periodic;                 // why no record of the point can be periodic
  std::vector<std::pair<double, double>> resonances;  // lightly damped modes (fn Hz, zeta)
};

struct RecordOut {
  data::RawRecord raw;
  long rhs = 0;
  bool periodic = false;
  int periods = 0;
  std::string settle_reason;  // non-empty: the record settled, and why
  double search_s = 0, orbit_s = 0, settle_run_s = 0;  // PointInfo's stages for this record
};

double SecondsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// The samples of one record: from its periodic state when there is one (the orbit over one
// period, repeated), else after the settle time.
models::SimulationResult RecordResponse(RecordSimulator& sim, const signal::TestPlan& plan, const PointJob& job,
                                        std::size_t point, std::size_t record, const signal::MultiSine& exc,
                                        const std::vector<std::string>& names, const VirtualTestOptions& options,
                                        const models::SimulationOptions& sim_options, RecordOut& out) {
  const std::size_t n = plan.RecordSamples();
  const auto u0 = [&exc](double t) { return exc.Evaluate(t); };
  double settle = job.settle_s;
  std::vector<double> start;  // the settle path's start (empty: the steady state)
  std::string why = job.no_periodic;
  if (why.empty() && !sim.HasState()) why = "the simulator back end has no state access";
  // A tone on a lightly damped mode drives a resonance that a nonlinear element can make
  // bistable: the shooting may find an orbit the rig does not reach from rest (open_tc_d: an
  // 86 Hz tone on the 86 Hz shaft mode, zeta 5e-4, moved the record's 13 Hz TTFRF by 2 %).
  for (const double f : job.records[record].tones_Hz) {
    for (const auto& [fn, zeta] : job.resonances) {
      if (why.empty() && std::abs(f - fn) <= std::max(5 * plan.spectral.df_Hz, 3 * zeta * fn)) {
        why = fmt::format("the {:g} Hz tone sits on a lightly damped mode ({:.4g} Hz, zeta {:.2g}): the record settles "
                          "from rest, as the rig does", f, fn, zeta);
      }
    }
  }
  std::optional<RecordPeriod> period;
  std::vector<double> steady;  // the steady state, once asked for (the cold start, warm starts' offsets)
  const auto steady_state = [&]() -> const std::vector<double>& {
    if (steady.empty()) {
      sim.ResetToSteadyState();
      steady = sim.State();
    }
    return steady;
  };
  if (why.empty()) {
    std::vector<double> tones = job.records[record].tones_Hz;
    tones.insert(tones.end(), job.own_frequencies_Hz.begin(), job.own_frequencies_Hz.end());
    period = CommonPeriod(tones, plan.spectral.df_Hz, &why);
  }
  const std::size_t plan_record = static_cast<std::size_t>(job.records[record].index);
  std::vector<double> x;
  if (period) {
    // The search needs about n + 2 periods from a cold start (n states: the mixing's history
    // fills), a few from a warm one; when that is longer than the settle path, settle.
    x = options.warm_starts ? options.warm_starts->Get(point, plan_record) : std::vector<double>{};
    if (x.size() == job.atol.size()) {  // stored as the offset from the steady state (PeriodicWarmStarts)
      const std::vector<double>& x_steady = steady_state();
      for (std::size_t i = 0; i < x.size(); ++i) x[i] += x_steady[i];
    }
    const bool warm = x.size() == job.atol.size();
    const int n_states = static_cast<int>(job.atol.size());
    const double expected_s = (warm ? 6 : n_states + 2) * period->period_s;
    if (options.periodic_options.max_periods <= 0 && expected_s > settle + plan.record_s) {
      why = fmt::format("the search for the periodic state (about {} periods of {:.3g} s) would take longer than the "
                        "settle and the record ({:.3g} s)", warm ? 6 : n_states + 2, period->period_s,
                        settle + plan.record_s);
      period.reset();
    }
  }
  if (period) {
    if (x.size() != job.atol.size()) x = steady_state();
    PeriodicOptions po = options.periodic_options;
    if (po.max_periods <= 0) {
      po.max_periods = std::max(static_cast<int>(job.atol.size()) + 4,
                                static_cast<int>((settle + plan.record_s) / period->period_s));
    }
    const auto t_search = std::chrono::steady_clock::now();
    PeriodicResult pr = FindPeriodicState(sim, u0, *period, plan.fs_Hz, names, std::move(x), job.atol,
                                          sim_options.rtol, job.neutral, po);
    out.search_s = SecondsSince(t_search);
    out.periods = pr.periods;
    out.rhs += pr.rhs_evaluations;
    if (pr.converged) {
      if (options.warm_starts) {
        std::vector<double> offset = pr.x0;
        const std::vector<double>& x_steady = steady_state();
        for (std::size_t i = 0; i < offset.size(); ++i) offset[i] -= x_steady[i];
        options.warm_starts->Put(point, plan_record, std::move(offset));
      }
      models::SimulationResult r;
      r.names = names;
      const double block = plan.fs_Hz / plan.spectral.df_Hz;  // samples of one 1/df block
      const auto nb = static_cast<std::size_t>(std::llround(block));
      const std::size_t whole = std::abs(block - static_cast<double>(nb)) <= 1e-9 * block ? nb : 0;
      const auto t_sample = std::chrono::steady_clock::now();
      for (const auto& v : pr.values) r.values.push_back(SamplePeriodic(v, period->period_s, plan.fs_Hz, n, whole));
      out.orbit_s = SecondsSince(t_sample);
      out.periodic = true;
      return r;
    }
    why = pr.reason;
    // Settle from the best iterate, for whole periods: the excitation phase at the record start
    // is the same as from the steady state.
    start = std::move(pr.x0);
    settle = std::ceil(settle / period->period_s - 1e-9) * period->period_s;
  }
  out.settle_reason = why.empty() ? "settle" : why;
  std::vector<double> times(n);
  for (std::size_t k = 0; k < n; ++k) times[k] = settle + static_cast<double>(k) / plan.fs_Hz;
  if (start.empty()) {
    sim.ResetToSteadyState();
  } else {
    sim.SetState(start, 0.0);
  }
  const auto u = [&exc, settle](double t) { return exc.Evaluate(t - settle); };
  const auto t_run = std::chrono::steady_clock::now();
  models::SimulationResult r = sim.Run(times, names, u);
  out.settle_run_s = SecondsSince(t_run);
  out.rhs += r.rhs_evaluations;
  return r;
}

RecordOut SimulateRecord(RecordSimulator& sim, const signal::TestPlan& plan, const PointJob& job,
                         std::size_t point, std::size_t record, const ChannelMap& ch,
                         const VirtualTestOptions& options, const models::SimulationOptions& sim_options) {
  const signal::MultiSine exc = signal::RecordExcitation(plan, point, record);
  const std::size_t n = plan.RecordSamples();
  std::vector<std::string> names;
  if (!ch.t_in.empty()) names.push_back(ch.t_in);
  names.push_back(ch.t_out);
  if (!ch.s_in.empty()) {
    names.push_back(ch.s_in);
    names.push_back(ch.s_out);
  }
  RecordOut out;
  models::SimulationResult r = RecordResponse(sim, plan, job, point, record, exc, names, options, sim_options, out);
  if (r.values.size() != names.size()) {
    throw std::runtime_error(fmt::format("virtual test: simulator returned {} signals for {} requested",
                                         r.values.size(), names.size()));
  }
  for (const auto& v : r.values) {
    if (v.size() != n) throw std::runtime_error("virtual test: simulator returned a wrong number of samples");
  }
  signal::RecordSignals sig;
  sig.fs_Hz = plan.fs_Hz;
  sig.tones_Hz = job.records[record].tones_Hz;
  std::size_t i = 0;
  if (ch.t_in.empty()) {
    sig.t_in_Nm = exc.Sample(plan.fs_Hz, n, 0.0);  // the excitation torque is the input signal
  } else {
    sig.t_in_Nm = std::move(r.values[i++]);
  }
  sig.t_out_Nm = std::move(r.values[i++]);
  if (!ch.s_in.empty()) {
    sig.s_in_rpm = std::move(r.values[i++]);
    sig.s_out_rpm = std::move(r.values[i++]);
    for (double& x : sig.s_in_rpm) x *= kRadPerSToRpm;
    for (double& x : sig.s_out_rpm) x *= kRadPerSToRpm;
  }
  if (options.record_hook) options.record_hook(point, record, *job.plan_point, sig);
  out.raw.name = std::to_string(job.records[record].index);
  out.raw.fs_Hz = sig.fs_Hz;
  out.raw.tones_Hz = sig.tones_Hz;
  out.raw.phases_deg = job.records[record].phases_deg;
  out.raw.t_in_Nm = std::move(sig.t_in_Nm);
  out.raw.t_out_Nm = std::move(sig.t_out_Nm);
  out.raw.s_in_rpm = std::move(sig.s_in_rpm);
  out.raw.s_out_rpm = std::move(sig.s_out_rpm);
  return out;
}

data::MeasuredPoint MakePoint(const signal::OperatingPoint& p) {
  data::MeasuredPoint m;
  m.id = p.label;
  m.output_speed_rpm = p.speed_rpm;
  m.mean_torque_Nm = p.mean_torque_Nm;
  m.dynamic_torque_Nm = p.amplitude_Nm;
  m.clutch = p.clutch;
  m.excitation = "virtual test (multi-sine)";
  return m;
}

// Runs the given points (indices into plan.points) with one work queue over all records.
std::vector<data::MeasuredPoint> RunPoints(const models::Network& net, const std::vector<double>& params,
                                           const signal::TestPlan& plan, const std::vector<std::size_t>& which,
                                           const VirtualTestOptions& options, std::vector<PointInfo>* infos,
                                           long* rhs_total) {
  ValidatePlanForModel(net, plan);
  for (const auto& e : net.elements) {  // the records are simulated as periodic (the linear mode ignores waveforms)
    if (e->HasAperiodicSignals()) {
      throw std::invalid_argument(fmt::format("{}: model '{}': {} '{}' has waveforms (ramps, steps, tables, started sines): "
                                              "a test plan's records must be periodic; run it with `ttfit simulate` "
                                              "without a plan", plan.source.empty() ? "plan" : plan.source, net.name,
                                              e->type(), e->name()));
    }
  }
  const SimulatorFactory factory = ResolveFactory(options);
  const ChannelMap ch = MapChannels(net);
  // Accuracy bound of the fixed-step path: omega_max h <= 0.2 at the plan's highest tone
  // (RK4 forced-response error ~ (omega h)^4 / 120 = 1.3e-5).
  models::SimulationOptions sim_options = options.simulation;
  if (sim_options.fixed_step_max_s <= 0) {
    double f_max = 0;
    for (const std::size_t p : which)
      for (const auto& rec : plan.RecordsAt(p))
        for (double f : rec.tones_Hz) f_max = std::max(f_max, f);
    if (f_max > 0) sim_options.fixed_step_max_s = 0.2 / (2.0 * kPi * f_max);
  }

  std::vector<PointJob> jobs(which.size());
  std::vector<PointInfo> info(which.size());
  std::vector<std::pair<std::size_t, std::size_t>> items;  // (job, record)
  for (std::size_t j = 0; j < which.size(); ++j) {
    const auto t_setup = std::chrono::steady_clock::now();
    const std::size_t p = which[j];
    PointJob& job = jobs[j];
    job.plan_point = &plan.points[p];
    job.assembly = std::make_unique<models::Assembly>(net, params, ToModelPoint(plan.points[p]));
    job.records = plan.RecordsAt(p);
    job.settle_s = SettleTime(*job.assembly, plan, options, &info[j], options.periodic ? &job.resonances : nullptr);
    const models::Assembly& a = *job.assembly;
    for (const auto& e : net.elements) {
      const auto f = e->OwnFrequencies_Hz(a.params().data());
      job.own_frequencies_Hz.insert(job.own_frequencies_Hz.end(), f.begin(), f.end());
    }
    if (a.holds_clutches()) {
      job.free_assembly = std::make_unique<models::Assembly>(a.WithClutchesFree());
    }
    job.atol = models::StateTolerances(job.simulated(), sim_options);
    if (!options.periodic) {
      job.no_periodic = "periodic steady state off";
    } else {
      job.neutral = NeutralDirections(job.simulated());  // a clutch's slip angle among them: no force depends on it
    }
    for (std::size_t r = 0; r < job.records.size(); ++r) items.emplace_back(j, r);
    info[j].setup_s = SecondsSince(t_setup);
  }

  std::vector<RecordOut> outs(items.size());
  unsigned n_threads = options.threads ? options.threads : std::max(1u, std::thread::hardware_concurrency());
  n_threads = static_cast<unsigned>(std::min<std::size_t>(n_threads, std::max<std::size_t>(1, items.size())));
  // one simulator per worker, reused across consecutive records of the same point; the first
  // failure cancels the records not yet started and is rethrown here (common/parallel_for.hpp)
  struct WorkerSim {
    std::size_t job = static_cast<std::size_t>(-1);
    std::unique_ptr<RecordSimulator> sim;
  };
  std::vector<WorkerSim> sims(n_threads);
  std::mutex mu;
  std::size_t done = 0;
  auto progress_done = [&] {  // the progress line is ended even when a record fails
    if (options.progress && !items.empty()) std::fprintf(stderr, "\n");
  };
  try {
    ParallelFor(items.size(), static_cast<int>(n_threads), [&](std::size_t i, int worker) {
      const auto [j, r] = items[i];
      WorkerSim& ws = sims[static_cast<std::size_t>(worker)];
      if (!ws.sim || ws.job != j) {
        // the assembly the periodic search's states belong to (a held clutch free to slip)
        ws.sim = factory(jobs[j].simulated(), sim_options);
        ws.job = j;
      }
      outs[i] = SimulateRecord(*ws.sim, plan, jobs[j], which[j], r, ch, options, sim_options);
      if (options.progress) {
        std::lock_guard<std::mutex> lock(mu);
        ++done;
        std::fprintf(stderr, "\rpoint %zu/%zu record %zu/%zu (%zu/%zu done)   ", which[j] + 1,
                     plan.points.size(), r + 1, jobs[j].records.size(), done, items.size());
        std::fflush(stderr);
      }
    });
  } catch (...) {
    progress_done();
    throw;
  }
  progress_done();

  std::vector<data::MeasuredPoint> points;
  std::size_t i = 0;
  for (std::size_t j = 0; j < jobs.size(); ++j) {
    data::MeasuredPoint m = MakePoint(*jobs[j].plan_point);
    for (std::size_t r = 0; r < jobs[j].records.size(); ++r, ++i) {
      if (rhs_total) *rhs_total += outs[i].rhs;
      PointInfo& pi = info[j];
      pi.periods += outs[i].periods;
      pi.search_s += outs[i].search_s;
      pi.orbit_s += outs[i].orbit_s;
      pi.settle_run_s += outs[i].settle_run_s;
      if (outs[i].periodic) {
        ++pi.periodic_records;
      } else {
        ++pi.settled_records;
        if (pi.settle_reason.empty()) pi.settle_reason = fmt::format("record {}: {}", m.records.size() + 1, outs[i].settle_reason);
      }
      m.records.push_back(std::move(outs[i].raw));
    }
    const auto t_processing = std::chrono::steady_clock::now();
    data::ProcessRecords(m, plan.spectral);  // an open converter's SR measured from the mean speeds
    info[j].processing_s = SecondsSince(t_processing);
    const signal::OperatingPoint& pp = *jobs[j].plan_point;
    if (!m.speed_ratio && pp.speed_ratio) {  // no speed channels: the plan's SR, as the lab would note it
      m.speed_ratio = pp.speed_ratio;
      m.input_speed_rpm = pp.speed_rpm / *pp.speed_ratio;
    }
    if (!options.keep_raw) m.records.clear();
    points.push_back(std::move(m));
  }
  if (infos) infos->insert(infos->end(), info.begin(), info.end());
  return points;
}

}  // namespace

std::vector<models::ToneRecord> PlanToneRecords(const signal::TestPlan& plan, std::size_t point) {
  std::vector<models::ToneRecord> out;
  for (const auto& r : plan.RecordsAt(point)) {
    models::ToneRecord t;
    t.frequency_Hz = r.tones_Hz;
    for (size_t k = 0; k < r.tones_Hz.size(); ++k) {
      t.phase_rad.push_back(k < r.phases_deg.size() ? r.phases_deg[k] * models::kDegToRad : 0.0);
    }
    out.push_back(std::move(t));
  }
  return out;
}

void ValidatePlanForModel(const models::Network& net, const signal::TestPlan& plan) {
  const std::string src = plan.source.empty() ? "plan" : plan.source;
  if (net.excitation_node < 0) {
    throw std::invalid_argument(fmt::format("{}: model '{}' has no excitation node for the test plan", src, net.name));
  }
  if (net.excitation_kind != models::ExcitationKind::Torque) {
    throw std::invalid_argument(
        fmt::format("{}: model '{}': the virtual test needs a torque excitation", src, net.name));
  }
  if (!net.FindSensor(net.ttfrf_output)) {
    throw std::invalid_argument(
        fmt::format("{}: model '{}' has no TTFRF output sensor '{}'", src, net.name, net.ttfrf_output));
  }
  if (!(plan.fs_Hz > 0)) throw std::invalid_argument(fmt::format("{}: sampling.fs: must be > 0", src));
  if (plan.points.empty()) throw std::invalid_argument(fmt::format("{}: points: the plan has no operating points", src));
  const std::size_t n = plan.RecordSamples();
  signal::Segmentation seg;
  try {
    seg = signal::ComputeSegmentation(n, plan.fs_Hz, plan.spectral);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(fmt::format("{}: sampling.record: {} s ({} samples) is too short for df = {} Hz: {}",
                                            src, plan.record_s, n, plan.spectral.df_Hz, e.what()));
  }
  const auto check = [&](const std::vector<signal::PlanRecord>& records) {
    for (const auto& rec : records) {
      for (double f : rec.tones_Hz) {
        if (f >= plan.fs_Hz / 2) {
          throw std::invalid_argument(fmt::format("{}: record {}: tone {} Hz is at or above Nyquist ({} Hz at fs = {} Hz)",
                                                  src, rec.index, f, plan.fs_Hz / 2, plan.fs_Hz));
        }
        try {
          signal::ToneBin(f, plan.fs_Hz, seg, plan.spectral);
        } catch (const std::invalid_argument& e) {
          throw std::invalid_argument(fmt::format("{}: record {}: {}", src, rec.index, e.what()));
        }
      }
    }
  };
  check(plan.records);
  for (const auto& records : plan.point_records) check(records);  // explicit records that differ per point
}

double RequiredSettle_s(const models::Assembly& assembly, const signal::TestPlan& plan,
                        const VirtualTestOptions& options, PointInfo* info) {
  return SettleTime(assembly, plan, options, info, nullptr);
}

VirtualTestResult RunVirtualTest(const models::Model& model, const signal::TestPlan& plan,
                                 const VirtualTestOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  VirtualTestResult res;
  res.dataset.hardware = model.network->name;
  res.dataset.description = fmt::format("virtual test of {} with plan {}", model.network->name,
                                        plan.name.empty() ? plan.source : plan.name);
  std::vector<std::size_t> which(plan.points.size());
  for (std::size_t p = 0; p < which.size(); ++p) which[p] = p;
  res.dataset.points = RunPoints(*model.network, model.parameters.values(), plan, which, options, &res.points,
                                 &res.rhs_evaluations);
  res.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return res;
}

data::MeasuredPoint SimulateDatasetPoint(const models::Model& model, const std::vector<double>& params,
                                         const signal::TestPlan& plan, std::size_t point,
                                         const VirtualTestOptions& options, PointInfo* info) {
  if (point >= plan.points.size()) {
    throw std::out_of_range(fmt::format("SimulateDatasetPoint: point {} of a plan with {} points", point,
                                        plan.points.size()));
  }
  if (params.size() != model.parameters.values().size()) {
    throw std::invalid_argument(fmt::format("SimulateDatasetPoint: {} parameter values for a model with {}",
                                            params.size(), model.parameters.values().size()));
  }
  std::vector<PointInfo> infos;
  auto pts = RunPoints(*model.network, params, plan, {point}, options, &infos, nullptr);
  if (info) *info = infos.front();
  return std::move(pts.front());
}

}  // namespace ttfit::estimation
