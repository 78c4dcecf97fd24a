// The tuner (tune.hpp): evaluation of a design (peaks, rms, orders, constraints) and the solve
// (global search, epigraph local runs, robustness).
#include "estimation/tune/tune.hpp"

#include "estimation/calibration/calibration.hpp"
#include "estimation/nlopt_handle.hpp"
#include "estimation/signal/test_plan.hpp"
#include "estimation/virtual_test/virtual_test.hpp"
#include "models/assembly.hpp"
#include "models/error.hpp"
#include "models/linear.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numeric>

namespace ttfit::tune {
namespace {

constexpr double kFdStep = 1e-7;           // forward-difference step in scaled coordinates (magnitudes)
constexpr double kFdStepConstraints = 1e-5;  // ... of the constraints (a mode's fn comes from a
                                             // describing-function fixed point, converged to 1e-11)
constexpr int kMaxPeakSlots = 8;           // epigraph constraints per point
constexpr double kFailedValue = 1e3;       // a constraint (dB or scaled) where the model fails
constexpr double kPenalty = 100;           // global search: dB per unit of scaled violation
constexpr int kMaxPasses = 6;              // local passes per start (the peaks re-counted)

double Db(double mag) { return 20.0 * std::log10(std::max(mag, 1e-300)); }

// The rms of magnitudes given in dB, in dB.
double RmsOfDb(const std::vector<double>& db) {
  double ss = 0;
  for (double x : db) ss += std::pow(10.0, x / 10.0);
  return 10.0 * std::log10(ss / static_cast<double>(db.size()));
}

// The feasible-first rule (the constraints holding first, then the lower objective; among
// infeasible designs the smaller violation): is (obj_a, viol_a) better than (obj_b, viol_b) by
// more than `margin` dB?
bool Better(double obj_a, double viol_a, double obj_b, double viol_b, double margin = 0) {
  const bool fa = viol_a <= kFeasible, fb = viol_b <= kFeasible;
  if (fa != fb) return fa;
  return fa ? obj_a < obj_b - margin : viol_a < viol_b - margin * 1e-3;
}

std::vector<double> Magnitudes(const models::Assembly& a, const std::vector<double>& f) {
  const models::Ttfrf t = models::ComputeTtfrf(a, f);
  return t.magnitude;
}

}  // namespace

Tuner::Tuner(TuneConfig config, models::Model model) : config_(std::move(config)), model_(std::move(model)) {
  if (config_.band) grid_ = models::LinearFrequencies(config_.band->lo_Hz, config_.band->hi_Hz, config_.resolution);
}

std::vector<double> Tuner::Initial() const {
  std::vector<double> v;
  for (const auto& p : config_.parameters) v.push_back(p.initial_si);
  return v;
}

double Tuner::ToScaled(int i, double si) const {
  const auto& p = config_.parameters[static_cast<size_t>(i)];
  if (p.scale == Scale::Log) return (std::log(si) - std::log(p.lower_si)) / (std::log(p.upper_si) - std::log(p.lower_si));
  return (si - p.lower_si) / (p.upper_si - p.lower_si);
}

double Tuner::FromScaled(int i, double u) const {
  const auto& p = config_.parameters[static_cast<size_t>(i)];
  if (p.scale == Scale::Log) return std::exp(std::log(p.lower_si) + u * (std::log(p.upper_si) - std::log(p.lower_si)));
  return p.lower_si + u * (p.upper_si - p.lower_si);
}

std::vector<double> Tuner::FromScaled(const std::vector<double>& u) const {
  std::vector<double> d(u.size());
  for (size_t i = 0; i < u.size(); ++i) d[i] = FromScaled(static_cast<int>(i), std::clamp(u[i], 0.0, 1.0));
  return d;
}

std::vector<double> Tuner::ObjectiveFrequencies(size_t p) const {
  if (config_.objective != ObjectiveKind::Orders) return grid_;
  std::vector<double> f;
  for (double o : config_.orders) f.push_back(OrderFrequency(o, config_.points[p].speed_rpm));
  return f;
}

std::vector<double> Tuner::FullParameters(const std::vector<double>& design_si) const {
  models::ParameterSet ps = model_.parameters;
  for (size_t i = 0; i < design_si.size(); ++i) ps.SetByIndex(config_.parameters[i].index, design_si[i]);
  return ps.values();
}

namespace {

models::OperatingPoint Op(const TunePoint& p) {
  return {p.speed_rpm * models::kRpmToRadPerS, p.mean_torque_Nm, p.amplitude_Nm, p.clutch_open};
}

// Every local maximum of db over the grid f (an end point counts when it is above its
// neighbour), refined by golden section on the TTFRF to 1e-9 relative in frequency: an interior
// maximum between its grid neighbours, an end point's between it and its neighbour (it stays at
// the band's edge unless the magnitude rises inside).
std::vector<Peak> FindPeaks(const models::Assembly& a, const std::vector<double>& f, const std::vector<double>& db) {
  const size_t n = f.size();
  std::vector<Peak> peaks;
  std::vector<std::pair<double, double>> brackets;  // one per peak
  for (size_t i = 0; i < n && n >= 2; ++i) {
    const bool left = i == 0 || db[i] >= db[i - 1];
    const bool right = i + 1 == n || db[i] > db[i + 1];
    if (!left || !right) continue;
    const bool edge = i == 0 || i + 1 == n;
    peaks.push_back({f[i], db[i], edge});
    brackets.emplace_back(f[i == 0 ? 0 : i - 1], f[i + 1 == n ? n - 1 : i + 1]);
  }
  if (brackets.empty()) return peaks;
  // golden section on all maxima at once: one TTFRF evaluation per iteration
  const double g = (std::sqrt(5.0) - 1) / 2;
  const size_t k = brackets.size();
  std::vector<double> lo(k), hi(k), x1(k), x2(k), v1(k), v2(k);
  for (size_t j = 0; j < k; ++j) {
    lo[j] = brackets[j].first, hi[j] = brackets[j].second;
    x1[j] = hi[j] - g * (hi[j] - lo[j]);
    x2[j] = lo[j] + g * (hi[j] - lo[j]);
  }
  std::vector<double> both(x1);
  both.insert(both.end(), x2.begin(), x2.end());
  const auto m0 = Magnitudes(a, both);
  for (size_t j = 0; j < k; ++j) v1[j] = Db(m0[j]), v2[j] = Db(m0[k + j]);
  for (int it = 0; it < 200; ++it) {
    std::vector<size_t> open;
    for (size_t j = 0; j < k; ++j) {
      if (hi[j] - lo[j] > 1e-9 * hi[j]) open.push_back(j);
    }
    if (open.empty()) break;
    std::vector<double> probe;
    std::vector<bool> left;
    for (size_t j : open) {
      if (v1[j] > v2[j]) {  // the maximum lies in [lo, x2]
        hi[j] = x2[j], x2[j] = x1[j], v2[j] = v1[j];
        x1[j] = hi[j] - g * (hi[j] - lo[j]);
        probe.push_back(x1[j]);
        left.push_back(true);
      } else {
        lo[j] = x1[j], x1[j] = x2[j], v1[j] = v2[j];
        x2[j] = lo[j] + g * (hi[j] - lo[j]);
        probe.push_back(x2[j]);
        left.push_back(false);
      }
    }
    const auto m = Magnitudes(a, probe);
    for (size_t q = 0; q < open.size(); ++q) (left[q] ? v1[open[q]] : v2[open[q]]) = Db(m[q]);
  }
  for (size_t j = 0; j < k; ++j) {
    const double best = std::max(v1[j], v2[j]);
    if (best > peaks[j].db) peaks[j] = {v1[j] > v2[j] ? x1[j] : x2[j], best, false};
  }
  return peaks;
}

}  // namespace

std::vector<std::vector<double>> Tuner::GridDb(const std::vector<double>& design_si) const {
  const std::vector<double> params = FullParameters(design_si);
  std::vector<std::vector<double>> out;
  for (size_t p = 0; p < config_.points.size(); ++p) {
    const models::Assembly a(*model_.network, params, Op(config_.points[p]));
    std::vector<double> db;
    for (double m : Magnitudes(a, ObjectiveFrequencies(p))) db.push_back(Db(m));
    out.push_back(std::move(db));
  }
  return out;
}

std::vector<std::vector<double>> Tuner::MagnitudeDb(const std::vector<double>& design_si,
                                                    const std::vector<std::vector<double>>& frequencies_Hz) const {
  const std::vector<double> params = FullParameters(design_si);
  std::vector<std::vector<double>> out(config_.points.size());
  for (size_t p = 0; p < config_.points.size(); ++p) {
    if (frequencies_Hz[p].empty()) continue;
    const models::Assembly a(*model_.network, params, Op(config_.points[p]));
    for (double m : Magnitudes(a, frequencies_Hz[p])) out[p].push_back(Db(m));
  }
  return out;
}

std::vector<std::pair<double, double>> Tuner::Modes(const std::vector<double>& design_si, size_t p) const {
  const models::Assembly a(*model_.network, FullParameters(design_si), Op(config_.points[p]));
  auto oscillatory = [](const models::StateSpace& ss) {
    std::vector<std::pair<double, double>> v;
    for (const auto& m : models::ComputeModes(ss)) {
      if (m.kind == "oscillatory") v.emplace_back(m.fn_Hz, m.zeta);
    }
    return v;
  };
  // a model without amplitude-dependent elements has one linearisation
  if (models::DescribingContexts(a, 1.0).empty()) return oscillatory(models::ComputeStateSpace(a));
  // else each mode at the describing function of a tone at its own frequency (fixed point)
  std::vector<std::pair<double, double>> modes;
  double f_ref = 10;
  for (const auto& c : config_.constraints) {
    if (c.kind == Constraint::Kind::ModeOutside) f_ref = 0.5 * (c.band.lo_Hz + c.band.hi_Hz);
  }
  auto ctx = models::DescribingContexts(a, f_ref);
  for (const auto& start : oscillatory(models::ComputeStateSpace(a, &ctx))) {
    std::pair<double, double> m = start;
    for (int it = 0; it < 40; ++it) {
      auto c = models::DescribingContexts(a, m.first);
      const auto cand = oscillatory(models::ComputeStateSpace(a, &c));
      if (cand.empty()) break;
      const auto near = *std::min_element(cand.begin(), cand.end(), [&](const auto& x, const auto& y) {
        return std::abs(x.first - m.first) < std::abs(y.first - m.first);
      });
      const bool converged = std::abs(near.first - m.first) <= 1e-11 * m.first;
      m = near;
      if (converged) break;
    }
    modes.push_back(m);
  }
  return modes;
}

Evaluation Tuner::Evaluate(const std::vector<double>& design_si) const {
  Evaluation e;
  const std::vector<double> params = FullParameters(design_si);
  double sum_sq = 0;
  size_t count = 0;
  e.objective_db = -std::numeric_limits<double>::infinity();
  for (size_t p = 0; p < config_.points.size(); ++p) {
    const models::Assembly a(*model_.network, params, Op(config_.points[p]));
    PointValue pv;
    if (config_.objective == ObjectiveKind::Orders) {
      const std::vector<double> f = ObjectiveFrequencies(p);
      const auto m = Magnitudes(a, f);
      pv.db = -std::numeric_limits<double>::infinity();
      for (size_t i = 0; i < f.size(); ++i) {
        pv.peaks.push_back({f[i], Db(m[i]), false});
        if (Db(m[i]) > pv.db) pv.db = Db(m[i]), pv.frequency_Hz = f[i];
      }
    } else {
      const auto m = Magnitudes(a, grid_);
      std::vector<double> db;
      double ss = 0;
      for (double x : m) db.push_back(Db(x)), ss += x * x;
      sum_sq += ss;
      count += m.size();
      pv.peaks = FindPeaks(a, grid_, db);
      if (config_.objective == ObjectiveKind::Rms) {
        pv.db = Db(std::sqrt(ss / static_cast<double>(m.size())));
      } else {
        pv.db = -std::numeric_limits<double>::infinity();
        for (const auto& pk : pv.peaks) {
          if (pk.db > pv.db) pv.db = pk.db, pv.frequency_Hz = pk.frequency_Hz;
        }
      }
    }
    e.objective_db = std::max(e.objective_db, pv.db);
    e.points.push_back(std::move(pv));
  }
  if (config_.objective == ObjectiveKind::Rms) e.objective_db = Db(std::sqrt(sum_sq / static_cast<double>(count)));
  e.constraints = Constraints(design_si);
  for (double g : e.constraints) e.max_violation = std::max(e.max_violation, g);
  return e;
}

std::vector<double> Tuner::Constraints(const std::vector<double>& design_si) const {
  const std::vector<double> params = FullParameters(design_si);
  std::vector<double> out;
  for (const auto& c : config_.constraints) {
    double g = -1;
    if (c.kind == Constraint::Kind::Ratio) {
      const double r = params[static_cast<size_t>(c.numerator_index)] / params[static_cast<size_t>(c.denominator_index)];
      if (!std::isfinite(r)) {
        g = kFailedValue;
      } else {
        g = -std::numeric_limits<double>::infinity();
        const auto scale = [](double limit) { return limit != 0 ? std::abs(limit) : 1.0; };
        if (c.min) g = std::max(g, (*c.min - r) / scale(*c.min));
        if (c.max) g = std::max(g, (r - *c.max) / scale(*c.max));
      }
    } else {
      const double w = c.band.hi_Hz - c.band.lo_Hz;
      for (size_t p = 0; p < config_.points.size(); ++p) {
        for (const auto& [fn, zeta] : Modes(design_si, p)) {
          if (zeta < c.max_zeta) g = std::max(g, std::min(fn - c.band.lo_Hz, c.band.hi_Hz - fn) / w);
        }
      }
    }
    out.push_back(g);
  }
  return out;
}

namespace {

// Forward differences of f: [0,1]^n -> R^m at u (f0 = f(u)) in scaled coordinates, the step
// reversed at the upper bound: jac[r * n + i] = d f_r / d u_i.
template <class F>
void ForwardJacobian(const double* u, int n, double step, const std::vector<double>& f0, F&& f, double* jac) {
  for (int i = 0; i < n; ++i) {
    std::vector<double> xu(u, u + n);
    const double h = xu[static_cast<size_t>(i)] + step <= 1 ? step : -step;
    xu[static_cast<size_t>(i)] += h;
    const std::vector<double> fi = f(xu);
    for (size_t r = 0; r < f0.size(); ++r) jac[r * static_cast<size_t>(n) + static_cast<size_t>(i)] = (fi[r] - f0[r]) / h;
  }
}

// One local run's problem for NLopt, in scaled coordinates u (and t, the epigraph's level).
struct LocalProblem {
  const Tuner* tuner = nullptr;
  const std::function<bool()>* should_stop = nullptr;
  nlopt_opt opt = nullptr;
  int n = 0;
  std::vector<int> slots;       // epigraph constraints per point
  std::vector<int> peaks_seen;  // the most peaks each point had in this run's evaluations
  long evaluations = 0;
  // The best design this run evaluated, by the feasible-first rule (the epigraph's level t only
  // bounds the objective: NLopt returns its best point feasible to the constraints' tolerance,
  // which the converging iterates, a hair above their peaks, may not be).
  std::vector<double> best_u;
  double best_objective = std::numeric_limits<double>::infinity(), best_violation = std::numeric_limits<double>::infinity();
  void Offer(const double* u, const Evaluation& e) {
    if (!best_u.empty() && !Better(e.objective_db, e.max_violation, best_objective, best_violation)) return;
    best_u.assign(u, u + n);
    best_objective = e.objective_db;
    best_violation = e.max_violation;
  }
  std::vector<double> Design(const double* u) const { return tuner->FromScaled(std::vector<double>(u, u + n)); }
  bool Stop() {
    if (*should_stop && (*should_stop)()) {
      nlopt_force_stop(opt);
      return true;
    }
    return false;
  }
  int num_constraints() const {
    return std::accumulate(slots.begin(), slots.end(), 0) + static_cast<int>(tuner->config().constraints.size());
  }
  // The epigraph's slot values (dB) and their frequencies from an evaluation: the point's
  // peaks by frequency, the last slot holding the largest of the rest, missing slots the
  // point's largest value.
  void Slots(const Evaluation& e, std::vector<double>& v, std::vector<std::vector<double>>& f,
             std::vector<std::vector<int>>& which) const {
    v.clear();
    f.assign(e.points.size(), {});
    which.assign(e.points.size(), {});
    for (size_t p = 0; p < e.points.size(); ++p) {
      const auto& pk = e.points[p].peaks;
      const int np = static_cast<int>(pk.size());
      const auto largest_from = [&](int first) {
        int best = -1;
        for (int j = first; j < np; ++j) {
          if (best < 0 || pk[static_cast<size_t>(j)].db > pk[static_cast<size_t>(best)].db) best = j;
        }
        return best;
      };
      for (int s = 0; s < slots[p]; ++s) {
        int best = s < slots[p] - 1 && s < np ? s : largest_from(std::min(s, np));
        if (best < 0) best = largest_from(0);  // fewer peaks than slots
        v.push_back(pk[static_cast<size_t>(best)].db);
        f[p].push_back(pk[static_cast<size_t>(best)].frequency_Hz);
        which[p].push_back(static_cast<int>(v.size()) - 1);
      }
    }
  }
};

// Epigraph: minimise t (the last variable).
double EpigraphObjective(unsigned n, const double* x, double* grad, void* data) {
  (void)data;
  if (grad) {
    std::fill(grad, grad + n, 0.0);
    grad[n - 1] = 1;
  }
  return x[n - 1];
}

// Epigraph constraints: slot_j(u) - t <= 0, then the user's constraints g(u) <= 0. Never throws
// across the C boundary: where the model fails every constraint is violated (kFailedValue).
void EpigraphConstraints(unsigned m, double* result, unsigned n, const double* x, double* grad, void* data) {
  auto* lp = static_cast<LocalProblem*>(data);
  ++lp->evaluations;
  if (grad) std::fill(grad, grad + m * n, 0.0);
  if (lp->Stop()) {
    std::fill(result, result + m, 0.0);
    return;
  }
  const int k = lp->n;
  try {
    const Evaluation e = lp->tuner->Evaluate(lp->Design(x));
    lp->Offer(x, e);
    for (size_t p = 0; p < e.points.size(); ++p) {
      lp->peaks_seen[p] = std::max(lp->peaks_seen[p], static_cast<int>(e.points[p].peaks.size()));
    }
    std::vector<double> v;
    std::vector<std::vector<double>> f;
    std::vector<std::vector<int>> which;
    lp->Slots(e, v, f, which);
    const size_t ns = v.size();
    for (size_t j = 0; j < ns; ++j) result[j] = v[j] - x[k];
    for (size_t c = 0; c < e.constraints.size(); ++c) result[ns + c] = e.constraints[c];
    if (!grad) return;
    // envelope theorem: a peak's derivative is the magnitude's at its (fixed) frequency
    std::vector<double> jac(ns * static_cast<size_t>(k));
    ForwardJacobian(x, k, kFdStep, v, [&](const std::vector<double>& u) {
      const auto db = lp->tuner->MagnitudeDb(lp->Design(u.data()), f);
      std::vector<double> out(ns);
      for (size_t p = 0; p < which.size(); ++p) {
        for (size_t s = 0; s < which[p].size(); ++s) out[static_cast<size_t>(which[p][s])] = db[p][s];
      }
      return out;
    }, jac.data());
    for (size_t j = 0; j < ns; ++j) {
      std::copy(jac.begin() + static_cast<long>(j * k), jac.begin() + static_cast<long>((j + 1) * k), grad + j * n);
      grad[j * n + static_cast<size_t>(k)] = -1;
    }
    if (!e.constraints.empty()) {
      std::vector<double> cj(e.constraints.size() * static_cast<size_t>(k));
      ForwardJacobian(x, k, kFdStepConstraints, e.constraints,
                      [&](const std::vector<double>& u) { return lp->tuner->Constraints(lp->Design(u.data())); }, cj.data());
      for (size_t c = 0; c < e.constraints.size(); ++c) {
        std::copy(cj.begin() + static_cast<long>(c * k), cj.begin() + static_cast<long>((c + 1) * k), grad + (ns + c) * n);
      }
    }
  } catch (const std::exception&) {
    std::fill(result, result + m, kFailedValue);
    if (grad) std::fill(grad, grad + m * n, 0.0);
  }
}

// rms: the objective itself.
double RmsObjective(unsigned n, const double* x, double* grad, void* data) {
  auto* lp = static_cast<LocalProblem*>(data);
  ++lp->evaluations;
  if (grad) std::fill(grad, grad + n, 0.0);
  if (lp->Stop()) return 0;
  const auto rms = [&](const std::vector<double>& u) {
    std::vector<double> all;
    for (const auto& v : lp->tuner->GridDb(lp->Design(u.data()))) all.insert(all.end(), v.begin(), v.end());
    return std::vector<double>{RmsOfDb(all)};
  };
  try {
    const std::vector<double> f0 = rms(std::vector<double>(x, x + n));
    if (grad) ForwardJacobian(x, static_cast<int>(n), kFdStep, f0, rms, grad);
    return f0[0];
  } catch (const std::exception&) {
    if (grad) std::fill(grad, grad + n, 0.0);
    return 1e30;
  }
}

void UserConstraints(unsigned m, double* result, unsigned n, const double* x, double* grad, void* data) {
  auto* lp = static_cast<LocalProblem*>(data);
  const auto g = [&](const std::vector<double>& u) { return lp->tuner->Constraints(lp->Design(u.data())); };
  try {
    const std::vector<double> g0 = g(std::vector<double>(x, x + n));
    std::copy(g0.begin(), g0.end(), result);
    if (grad) ForwardJacobian(x, static_cast<int>(n), kFdStepConstraints, g0, g, grad);
  } catch (const std::exception&) {
    std::fill(result, result + m, kFailedValue);
    if (grad) std::fill(grad, grad + m * n, 0.0);
  }
}

struct GlobalData {
  const Tuner* tuner;
  const std::function<bool()>* should_stop;
  nlopt_opt opt;
  long evaluations = 0;
};

// The global search's objective: the design's objective plus a penalty for violated constraints.
double PenalisedObjective(unsigned n, const double* u, double* grad, void* data) {
  (void)grad;
  auto* g = static_cast<GlobalData*>(data);
  ++g->evaluations;
  if (*g->should_stop && (*g->should_stop)()) {
    nlopt_force_stop(g->opt);
    return 1e30;
  }
  try {
    const Evaluation e = g->tuner->Evaluate(g->tuner->FromScaled(std::vector<double>(u, u + n)));
    return e.objective_db + kPenalty * e.max_violation;
  } catch (const std::exception&) {
    return 1e30;
  }
}

struct LocalPass {
  std::vector<double> u;        // the end, clamped to [0, 1]
  std::vector<int> peaks_seen;  // per point, the most peaks its evaluations had
  std::string result;           // NLopt's result
  long evaluations = 0;
  bool forced_stop = false;
};

// One local NLopt run from u (whose evaluation is `at_start`): SLSQP or COBYLA on the epigraph
// (peak, orders; `slots` constraints per point) or on the rms itself, with the user's constraints.
LocalPass RunLocalPass(const Tuner& tuner, const std::function<bool()>& should_stop, const std::vector<double>& u,
                       const Evaluation& at_start, const std::vector<int>& slots) {
  const auto& cfg = tuner.config();
  const int n = tuner.num_parameters();
  const bool epigraph = cfg.objective != ObjectiveKind::Rms;
  LocalProblem lp;
  lp.tuner = &tuner;
  lp.should_stop = &should_stop;
  lp.n = n;
  lp.peaks_seen.assign(slots.size(), 0);
  const nlopt_algorithm alg = cfg.solver.local == LocalAlgorithm::Slsqp ? NLOPT_LD_SLSQP : NLOPT_LN_COBYLA;
  const unsigned nv = static_cast<unsigned>(n + (epigraph ? 1 : 0));
  const estimation::NloptHandle opt(alg, nv, "tune: local search");
  lp.opt = opt.get();
  std::vector<double> lo(nv, 0.0), hi(nv, 1.0), x(u);
  if (epigraph) {
    lp.slots = slots;
    lo[nv - 1] = -1000, hi[nv - 1] = 1000;  // dB
    x.push_back(at_start.objective_db + 1e-3);
  }
  opt.Check(nlopt_set_lower_bounds(opt.get(), lo.data()), "nlopt_set_lower_bounds");
  opt.Check(nlopt_set_upper_bounds(opt.get(), hi.data()), "nlopt_set_upper_bounds");
  const unsigned m = static_cast<unsigned>(epigraph ? lp.num_constraints() : static_cast<int>(cfg.constraints.size()));
  std::vector<double> tol(m, 1e-10);
  if (epigraph) {
    opt.Check(nlopt_set_min_objective(opt.get(), EpigraphObjective, &lp), "nlopt_set_min_objective");
    opt.Check(nlopt_add_inequality_mconstraint(opt.get(), m, EpigraphConstraints, &lp, tol.data()),
              "nlopt_add_inequality_mconstraint");
  } else {
    opt.Check(nlopt_set_min_objective(opt.get(), RmsObjective, &lp), "nlopt_set_min_objective");
    if (m > 0) {
      opt.Check(nlopt_add_inequality_mconstraint(opt.get(), m, UserConstraints, &lp, tol.data()),
                "nlopt_add_inequality_mconstraint");
    }
  }
  opt.Check(nlopt_set_xtol_rel(opt.get(), cfg.solver.xtol), "nlopt_set_xtol_rel");
  opt.Check(nlopt_set_ftol_abs(opt.get(), 1e-12), "nlopt_set_ftol_abs");
  opt.Check(nlopt_set_maxeval(opt.get(), cfg.solver.max_evaluations), "nlopt_set_maxeval");
  double f = 0;
  const nlopt_result res = nlopt_optimize(opt.get(), x.data(), &f);
  LocalPass out;
  out.result = estimation::NloptResultText(res);
  out.evaluations = lp.evaluations;
  out.forced_stop = res == NLOPT_FORCED_STOP;
  out.peaks_seen = lp.peaks_seen;
  x.resize(static_cast<size_t>(n));
  if (epigraph && !lp.best_u.empty()) x = lp.best_u;
  for (double& v : x) v = std::clamp(v, 0.0, 1.0);
  out.u = std::move(x);
  return out;
}

// Each tuned value at -+ its tolerance (the others tuned), then every corner of the tolerance
// box (2 to 10 parameters). A value the model cannot be evaluated at leaves the row's worst
// change NaN and says why.
std::vector<RobustnessRow> Robustness(const Tuner& tuner, const TuneResult& r) {
  const auto& cfg = tuner.config();
  const int n = tuner.num_parameters();
  std::vector<RobustnessRow> rows;
  const auto eval = [&](const std::vector<double>& d, RobustnessRow& row) {
    try {
      const Evaluation e = tuner.Evaluate(d);
      row.constraints_hold = row.constraints_hold && e.max_violation <= kFeasible;
      return e.objective_db;
    } catch (const std::exception& e) {
      if (row.note.empty()) row.note = e.what();
      row.failed = true;
      return std::numeric_limits<double>::quiet_NaN();
    }
  };
  for (int i = 0; i < n; ++i) {
    const auto& p = cfg.parameters[static_cast<size_t>(i)];
    const double v = r.tuned_si[static_cast<size_t>(i)];
    const double dv = p.tolerance_relative ? p.tolerance * std::abs(v) : p.tolerance;
    RobustnessRow row;
    row.parameter = p.path;
    row.low_si = v - dv, row.high_si = v + dv;
    std::vector<double> d = r.tuned_si;
    d[static_cast<size_t>(i)] = row.low_si;
    row.objective_low_db = eval(d, row);
    d[static_cast<size_t>(i)] = row.high_si;
    row.objective_high_db = eval(d, row);
    row.worst_change_db = row.failed ? std::numeric_limits<double>::quiet_NaN()
                                     : std::max(row.objective_low_db, row.objective_high_db) - r.after.objective_db;
    rows.push_back(row);
  }
  if (n >= 2 && n <= 10) {
    RobustnessRow row;
    row.parameter = "all (worst corner)";
    int failed = 0;
    double worst = -std::numeric_limits<double>::infinity();
    for (int mask = 0; mask < (1 << n); ++mask) {
      std::vector<double> d = r.tuned_si;
      for (int i = 0; i < n; ++i) {
        d[static_cast<size_t>(i)] = (mask >> i & 1) ? rows[static_cast<size_t>(i)].high_si : rows[static_cast<size_t>(i)].low_si;
      }
      const double obj = eval(d, row);
      if (std::isnan(obj)) {
        ++failed;
      } else if (obj > worst) {
        worst = obj;
        row.corner = mask;
      }
    }
    if (failed > 0) row.note = fmt::format("{} of {} corners could not be evaluated: {}", failed, 1 << n, row.note);
    row.objective_low_db = row.objective_high_db = row.failed ? std::numeric_limits<double>::quiet_NaN() : worst;
    row.worst_change_db = row.failed ? std::numeric_limits<double>::quiet_NaN() : worst - r.after.objective_db;
    rows.push_back(row);
  }
  return rows;
}

// The virtual test of the initial and the tuned design on the confirmation plan (stops between
// the two designs when asked).
Confirmation Confirm(const Tuner& t, const TuneResult& r, const std::function<void(const std::string&)>& line,
                     const std::function<bool()>& stopped) {
  const auto t0 = std::chrono::steady_clock::now();
  const auto& cfg = t.config();
  const signal::TestPlan plan = signal::LoadTestPlan(cfg.confirm_plan);
  Confirmation c;
  c.plan = cfg.confirm_plan;
  c.points.resize(plan.points.size());
  const bool rms = cfg.objective == ObjectiveKind::Rms;
  auto combine = [&](const std::vector<double>& db) {
    double v = rms ? 0.0 : -std::numeric_limits<double>::infinity();
    for (double x : db) v = rms ? v + std::pow(10.0, x / 10.0) : std::max(v, x);
    return rms ? 10.0 * std::log10(v / static_cast<double>(db.size())) : v;
  };
  for (int which = 0; which < 2 && !stopped(); ++which) {
    const std::vector<double>& design = which == 0 ? r.initial_si : r.tuned_si;
    models::Model m = t.model();
    m.parameters.mutable_values() = t.FullParameters(design);
    line(fmt::format("tune: confirming the {} design in the virtual test of {} ({} points)", which == 0 ? "initial" : "tuned",
                     plan.source, plan.points.size()));
    estimation::VirtualTestOptions vo;
    const estimation::VirtualTestResult vt = estimation::RunVirtualTest(m, plan, vo);
    std::vector<double> lin, test;
    for (size_t p = 0; p < plan.points.size(); ++p) {
      const auto& pt = plan.points[p];
      const std::string where = fmt::format("{}: plan point '{}'", plan.source, pt.label);
      const auto& meas = vt.dataset.points[p];
      const double test_db = ToneObjectiveDb(cfg, pt.speed_rpm, meas.frequency_Hz, meas.ttfrf, where);
      const models::Assembly a(*m.network, m.parameters.values(),
                               {pt.speed_rpm * models::kRpmToRadPerS, pt.mean_torque_Nm, pt.amplitude_Nm, pt.clutch == "open"});
      const auto records = estimation::PlanToneRecords(plan, p);
      const models::Ttfrf tf = models::ComputeTtfrf(a, plan.frequencies_Hz, records);
      const double lin_db = ToneObjectiveDb(cfg, pt.speed_rpm, tf.frequency_Hz, tf.magnitude, where);
      auto& cp = c.points[p];
      cp.label = pt.label;
      cp.speed_rpm = pt.speed_rpm;
      (which == 0 ? cp.test_initial_db : cp.test_tuned_db) = test_db;
      (which == 0 ? cp.linear_initial_db : cp.linear_tuned_db) = lin_db;
      lin.push_back(lin_db);
      test.push_back(test_db);
    }
    (which == 0 ? c.linear_initial_db : c.linear_tuned_db) = combine(lin);
    (which == 0 ? c.test_initial_db : c.test_tuned_db) = combine(test);
  }
  c.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  line(fmt::format("tune: virtual test: {:.4f} dB -> {:.4f} dB (linear model on the same tones: {:.4f} dB -> {:.4f} dB), {:.1f} s",
                   c.test_initial_db, c.test_tuned_db, c.linear_initial_db, c.linear_tuned_db, c.seconds));
  return c;
}

}  // namespace

double ToneObjectiveDb(const TuneConfig& c, double speed_rpm, const std::vector<double>& frequency_Hz,
                       const std::vector<double>& magnitude, const std::string& where) {
  if (c.objective == ObjectiveKind::Orders) {
    double v = -std::numeric_limits<double>::infinity();
    for (double o : c.orders) {
      const double f = OrderFrequency(o, speed_rpm);
      size_t best = frequency_Hz.size();
      for (size_t i = 0; i < frequency_Hz.size(); ++i) {
        if (best == frequency_Hz.size() || std::abs(frequency_Hz[i] - f) < std::abs(frequency_Hz[best] - f)) best = i;
      }
      if (best == frequency_Hz.size() || !(std::abs(frequency_Hz[best] - f) <= 0.01 * f)) {
        throw std::invalid_argument(fmt::format("{}: no tone within 1 % of order {} at {} rpm ({} Hz)", where, o, speed_rpm, f));
      }
      v = std::max(v, Db(magnitude[best]));
    }
    return v;
  }
  double peak = -std::numeric_limits<double>::infinity(), ss = 0;
  int n = 0;
  for (size_t i = 0; i < frequency_Hz.size(); ++i) {
    if (frequency_Hz[i] < c.band->lo_Hz || frequency_Hz[i] > c.band->hi_Hz) continue;
    peak = std::max(peak, Db(magnitude[i]));
    ss += magnitude[i] * magnitude[i];
    ++n;
  }
  if (n == 0) throw std::invalid_argument(fmt::format("{}: no tone in the objective's band [{}, {}] Hz", where, c.band->lo_Hz, c.band->hi_Hz));
  return c.objective == ObjectiveKind::Rms ? Db(std::sqrt(ss / n)) : peak;
}

TuneResult RunTune(const Tuner& tuner, const ProgressFn& progress, const std::function<bool()>& should_stop) {
  const auto t0 = std::chrono::steady_clock::now();
  const TuneConfig& cfg = tuner.config();
  const auto& sv = cfg.solver;
  auto line = [&](const std::string& s) {
    if (sv.progress && progress) progress(s);
  };
  const int n = tuner.num_parameters();
  TuneResult r;
  r.initial_si = tuner.Initial();
  try {
    r.before = tuner.Evaluate(r.initial_si);
  } catch (const models::ModelError&) {
    throw;
  } catch (const std::exception& e) {
    throw models::ComputationError(fmt::format("{}: the model cannot be evaluated at the initial design: {}", cfg.source, e.what()));
  }
  line(fmt::format("tune: initial objective {:.4f} dB ({} {}), max constraint violation {:.3g}", r.before.objective_db,
                   ToString(cfg.objective), cfg.objective == ObjectiveKind::Rms ? "rms" : "max", r.before.max_violation));

  std::vector<double> u0(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) u0[static_cast<size_t>(i)] = std::clamp(tuner.ToScaled(i, r.initial_si[static_cast<size_t>(i)]), 0.0, 1.0);
  // a stop during the global search leaves its best point out and the initial design as the result
  std::vector<std::pair<std::string, std::vector<double>>> starts{{"initial", u0}};

  if (sv.global != GlobalAlgorithm::None) {
    nlopt_algorithm alg = NLOPT_GN_DIRECT_L;
    if (sv.global == GlobalAlgorithm::Crs2) alg = NLOPT_GN_CRS2_LM;
    if (sv.global == GlobalAlgorithm::Isres) alg = NLOPT_GN_ISRES;
    nlopt_srand(sv.seed);
    const estimation::NloptHandle opt(alg, static_cast<unsigned>(n), "tune: global search");
    std::vector<double> lo(static_cast<size_t>(n), 0.0), hi(static_cast<size_t>(n), 1.0), u = u0;
    opt.Check(nlopt_set_lower_bounds(opt.get(), lo.data()), "nlopt_set_lower_bounds");
    opt.Check(nlopt_set_upper_bounds(opt.get(), hi.data()), "nlopt_set_upper_bounds");
    GlobalData gd{&tuner, &should_stop, opt.get()};
    opt.Check(nlopt_set_min_objective(opt.get(), PenalisedObjective, &gd), "nlopt_set_min_objective");
    opt.Check(nlopt_set_maxeval(opt.get(), sv.global_evaluations), "nlopt_set_maxeval");
    double f = 0;
    const nlopt_result res = nlopt_optimize(opt.get(), u.data(), &f);
    r.evaluations += gd.evaluations;
    r.global_result = estimation::NloptResultText(res);
    if (f < 1e29) r.global_objective_db = f;
    line(fmt::format("tune: global {}: {} after {} evaluations, best {:.4f} dB (penalised)", ToString(sv.global), r.global_result,
                     gd.evaluations, f));
    if (res > 0 || res == NLOPT_MAXEVAL_REACHED || res == NLOPT_ROUNDOFF_LIMITED) starts.emplace_back("global", u);
  }
  const int n_lhs = sv.multistart - static_cast<int>(starts.size());
  if (n_lhs > 0) {
    for (auto& s : calibration::LatinHypercube(n_lhs, std::vector<double>(static_cast<size_t>(n), 0.0),
                                               std::vector<double>(static_cast<size_t>(n), 1.0), sv.seed)) {
      starts.emplace_back("hypercube", std::move(s));
    }
  }

  const auto stopped = [&] { return should_stop && should_stop(); };
  std::vector<std::vector<double>> finals;
  for (size_t s = 0; s < starts.size() && !stopped(); ++s) {
    const auto& [origin, us] = starts[s];
    StartRun run;
    run.origin = origin;
    Evaluation es;
    try {
      es = tuner.Evaluate(tuner.FromScaled(us));
    } catch (const std::exception& e) {
      run.result = fmt::format("not started: the model cannot be evaluated there: {}", e.what());
      run.start_objective_db = run.objective_db = std::numeric_limits<double>::infinity();
      r.starts.push_back(run);
      finals.push_back(us);
      continue;
    }
    run.start_objective_db = es.objective_db;
    // The epigraph's slots follow the peaks at the pass's start; a pass that met more peaks (one
    // split in two near the optimum) is followed by another with a slot for each, from the best
    // design so far (the start or a pass's end, by the feasible-first rule), until a pass gains
    // nothing.
    std::vector<double> best_u = us;
    Evaluation best = es;
    std::vector<int> slots;
    for (const auto& p : es.points) slots.push_back(std::clamp(static_cast<int>(p.peaks.size()), 1, kMaxPeakSlots));
    for (int pass = 0; pass < kMaxPasses; ++pass) {
      const LocalPass lpass = RunLocalPass(tuner, should_stop, best_u, best, slots);
      run.result = lpass.result;
      run.evaluations += static_cast<int>(lpass.evaluations);
      r.evaluations += lpass.evaluations;
      bool more_slots = false;
      for (size_t p = 0; p < slots.size(); ++p) {
        const int k = std::clamp(std::max(slots[p], lpass.peaks_seen[p]), 1, kMaxPeakSlots);
        more_slots = more_slots || k > slots[p];
        slots[p] = k;
      }
      bool improved = false;
      try {
        const Evaluation ef = tuner.Evaluate(tuner.FromScaled(lpass.u));
        improved = Better(ef.objective_db, ef.max_violation, best.objective_db, best.max_violation, 1e-9);
        if (improved) best_u = lpass.u, best = ef;
      } catch (const std::exception& e) {
        run.result += fmt::format(" (the model cannot be evaluated at its end: {})", e.what());
      }
      if (lpass.forced_stop || stopped() || (!improved && !more_slots)) break;
    }
    run.objective_db = best.objective_db;
    run.max_violation = best.max_violation;
    line(fmt::format("tune: start {}/{} ({}): {:.4f} dB -> {:.4f} dB, {} evaluations, {}", s + 1, starts.size(), origin,
                     run.start_objective_db, run.objective_db, run.evaluations, run.result));
    r.starts.push_back(run);
    finals.push_back(best_u);
  }
  r.interrupted = stopped();

  // the best run by the feasible-first rule (the initial design when none ran)
  int best = -1;
  for (size_t s = 0; s < r.starts.size(); ++s) {
    const auto& a = r.starts[s];
    if (!std::isfinite(a.objective_db)) continue;
    const auto& b = r.starts[static_cast<size_t>(std::max(best, 0))];
    if (best < 0 || Better(a.objective_db, a.max_violation, b.objective_db, b.max_violation)) best = static_cast<int>(s);
  }
  if (best < 0 && !r.interrupted) {
    throw models::ComputationError(fmt::format("{}: no local run ended where the model can be evaluated", cfg.source));
  }
  r.best_start = best;
  r.tuned_si = best < 0 ? r.initial_si : tuner.FromScaled(finals[static_cast<size_t>(best)]);
  r.after = best < 0 ? r.before : tuner.Evaluate(r.tuned_si);
  r.feasible = r.after.max_violation <= kFeasible;
  if (r.interrupted) {
    r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return r;
  }
  r.robustness = Robustness(tuner, r);
  if (!cfg.confirm_plan.empty() && !stopped()) r.confirmation = Confirm(tuner, r, line, stopped);
  r.interrupted = stopped();
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  line(fmt::format("tune: done: {:.4f} dB -> {:.4f} dB in {:.2f} s ({} evaluations){}", r.before.objective_db,
                   r.after.objective_db, r.seconds, r.evaluations, r.feasible ? "" : "; a constraint does not hold"));
  return r;
}

}  // namespace ttfit::tune
