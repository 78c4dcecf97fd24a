// Solvers: seeded Latin-hypercube multistart, NLopt global search, Ceres LM with bounds inside an
// active-set loop, parallel finite differences with reuse (of the mode's model, or in time mode
// of the linear model), covariance from the SVD of the Jacobian.
#include "estimation/calibration/calibration.hpp"

#include "common/parallel_for.hpp"
#include "estimation/calibration/internal/jacobian.hpp"

#include <ceres/ceres.h>
#include <fmt/format.h>
#include <nlopt.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <numeric>
#include <optional>
#include <random>

namespace ttfit::calibration {
namespace {

// Time mode's stopping rule: relative cost changes below this are the virtual test's
// integration noise.
constexpr double kTimeCostTolerance = 1e-5;

// What one RunFit shares with its solvers: the observer (progress lines, stop requests) and
// whether a stop was requested.
struct RunContext {
  FitObserver* observer = nullptr;
  bool progress = false;  // solver.progress and an observer to tell
  std::atomic<bool> stopped{false};
  // Polls the observer (thread-safe by FitObserver's contract); once true, stays true.
  bool Stop() {
    if (stopped.load()) return true;
    if (observer && observer->ShouldStop()) stopped = true;
    return stopped.load();
  }
  template <typename... A>
  void Line(fmt::format_string<A...> f, A&&... a) {
    if (progress) observer->OnProgress(fmt::format(f, std::forward<A>(a)...));
  }
};

double Uniform01(std::mt19937_64& g) { return static_cast<double>(g() >> 11) * (1.0 / 9007199254740992.0); }

// The residual vector at the last point evaluated: Ceres evaluates an accepted candidate twice
// (residuals to test it, then residuals and Jacobian), and each active-set round starts where
// the last ended. A time-mode residual vector is a whole virtual test, so it is computed once.
struct ResidualCache {
  std::vector<double> u, r;
  bool Get(const double* x, double* out) const {
    if (u.empty() || !std::equal(u.begin(), u.end(), x)) return false;
    std::copy(r.begin(), r.end(), out);
    return true;
  }
  void Put(const double* x, const double* res, size_t k, size_t n) {
    u.assign(x, x + k);
    r.assign(res, res + n);
  }
};

// Finite-difference Jacobian (central or forward) with reuse: a column only re-evaluates the
// points its parameter affects (table knots touch their neighbours only). All (column, point,
// +/-) evaluations form one work queue (ParallelFor, common/parallel_for.hpp), so a few
// expensive time-mode points keep both cores busy.
class ParallelFdCost final : public ceres::CostFunction {
 public:
  // `central` false: forward differences (one evaluation per affected point and column; the
  // linear evaluator's describing-function fixed point is solved to 1e-10, far below the 1e-6
  // step, so the O(h) truncation error is what remains).
  // `linear`: differences of the describing-function linear model's residuals (time mode's
  // jacobian: linear), about the linear residuals at u.
  // `offset` (the surrogate): residuals are the linear model's plus this vector, and the
  // Jacobian is the linear model's (`linear` is implied).
  // `ctx` (optional): a stop request makes every evaluation fail at once.
  ParallelFdCost(const Problem& p, int threads, bool central, bool linear = false,
                 std::shared_ptr<ResidualCache> cache = nullptr, const std::vector<double>* offset = nullptr,
                 RunContext* ctx = nullptr)
      : p_(p), threads_(std::max(1, threads)), central_(central), linear_(linear || offset), cache_(std::move(cache)),
        offset_(offset), ctx_(ctx) {
    set_num_residuals(p.num_residuals());
    mutable_parameter_block_sizes()->push_back(p.num_parameters());
    lo_ = p.LowerScaled();
    hi_ = p.UpperScaled();
  }

  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    const double* u = parameters[0];
    if (ctx_ && ctx_->Stop()) return false;
    if (offset_) {
      if (!p_.LinearResiduals(u, residuals)) return false;
      for (size_t i = 0; i < offset_->size(); ++i) residuals[i] += (*offset_)[i];
    } else if (!cache_ || !cache_->Get(u, residuals)) {
      if (!p_.Residuals(u, residuals, threads_ > 1)) return false;
      if (cache_) cache_->Put(u, residuals, static_cast<size_t>(p_.num_parameters()), static_cast<size_t>(p_.num_residuals()));
    }
    if (jacobians && jacobians[0]) return Jacobian(u, residuals, jacobians[0]);
    return true;
  }

  // J row-major (num_residuals x num_parameters)
  bool Jacobian(const double* u, const double* r_mode, double* J) const {
    const int k = p_.num_parameters(), n = p_.num_residuals();
    const double* r0 = r_mode;
    std::vector<double> r_lin;
    if (linear_) {
      r_lin.assign(static_cast<size_t>(n), 0.0);
      const std::vector<double> full = p_.FullParams(u);
      for (int pt = 0; pt < static_cast<int>(p_.points().size()); ++pt) {
        if (!p_.PointResiduals(full, pt, r_lin.data(), /*linear=*/true)) return false;
      }
      p_.RegularizationResiduals(u, r_lin.data());
      r0 = r_lin.data();
    }
    std::fill(J, J + static_cast<size_t>(n) * k, 0.0);
    const double rel = p_.fd_step();
    std::vector<double> hp(static_cast<size_t>(k)), hm(static_cast<size_t>(k));
    std::vector<std::vector<double>> up(static_cast<size_t>(k)), um(static_cast<size_t>(k)), fp(static_cast<size_t>(k)),
        fm(static_cast<size_t>(k)), rp(static_cast<size_t>(k)), rm(static_cast<size_t>(k));
    struct Task {
      int j, pt;
      bool plus;
    };
    std::vector<Task> tasks;
    for (int j = 0; j < k; ++j) {
      const size_t js = static_cast<size_t>(j);
      const double h = rel * std::max(1.0, std::abs(u[j]));
      hp[js] = hm[js] = h;
      if (u[j] + hp[js] > hi_[js]) hp[js] = 0;
      if (u[j] - hm[js] < lo_[js]) hm[js] = 0;
      if (hp[js] == 0 && hm[js] == 0) hp[js] = h;
      if (!central_) {  // one side only: forward, or backward at the upper bound
        if (hp[js] > 0) {
          hm[js] = 0;
        } else {
          hm[js] = h;
        }
      }
      up[js].assign(u, u + k);
      um[js].assign(u, u + k);
      up[js][js] += hp[js];
      um[js][js] -= hm[js];
      fp[js] = p_.FullParams(up[js].data());
      fm[js] = p_.FullParams(um[js].data());
      rp[js].assign(r0, r0 + n);
      rm[js].assign(r0, r0 + n);
      for (int pt : p_.parameters()[js].points) {
        if (hp[js] > 0) tasks.push_back({j, pt, true});
        if (hm[js] > 0) tasks.push_back({j, pt, false});
      }
    }
    // a failed evaluation marks the Jacobian failed and the other tasks still run (every
    // failure is counted); a stop request cancels the tasks not yet started
    std::atomic<bool> ok{true};
    const bool all_ran = ParallelFor(tasks.size(), threads_, [&](size_t i) {
      const Task& t = tasks[i];
      const size_t js = static_cast<size_t>(t.j);
      if (ctx_ && ctx_->Stop()) return false;
      // each task writes only its point's block of its own column vector
      if (!p_.PointResiduals(t.plus ? fp[js] : fm[js], t.pt, t.plus ? rp[js].data() : rm[js].data(), linear_)) ok = false;
      return true;
    });
    if (!all_ran) ok = false;
    for (int j = 0; j < k; ++j) {
      const size_t js = static_cast<size_t>(j);
      p_.RegularizationResiduals(up[js].data(), rp[js].data());
      p_.RegularizationResiduals(um[js].data(), rm[js].data());
      const double inv = 1.0 / (hp[js] + hm[js]);
      for (int i = 0; i < n; ++i) J[static_cast<size_t>(i) * k + j] = (rp[js][static_cast<size_t>(i)] - rm[js][static_cast<size_t>(i)]) * inv;
    }
    return ok.load();
  }

 private:
  const Problem& p_;
  int threads_;
  bool central_, linear_;
  std::shared_ptr<ResidualCache> cache_;
  const std::vector<double>* offset_;
  RunContext* ctx_;
  std::vector<double> lo_, hi_;
};

// The LM solve's finite-difference Jacobian (internal::ChooseJacobian): of the surrogate when
// `offset` is given, else of the mode's residuals.
std::unique_ptr<ParallelFdCost> MakeSolveJacobian(const Problem& p, RunContext& ctx, std::shared_ptr<ResidualCache> cache,
                                                  const std::vector<double>* offset = nullptr) {
  const internal::JacobianChoice j =
      internal::ChooseJacobian(p.config(), offset ? internal::JacobianUse::kSurrogate : internal::JacobianUse::kSolve);
  return std::make_unique<ParallelFdCost>(p, p.config().solver.threads, j.central, j.linear_model, std::move(cache), offset,
                                          &ctx);
}

// The plain alternative: every residual, every time, serial central differences (Ceres).
struct PlainFunctor {
  const Problem* p;
  RunContext* ctx;
  bool operator()(double const* const* parameters, double* residuals) const {
    return !ctx->Stop() && p->Residuals(parameters[0], residuals);
  }
};

// Progress lines to the observer; aborts the solve when the observer asks to stop.
class Progress final : public ceres::IterationCallback {
 public:
  Progress(RunContext& ctx, int start, int n, bool on, int first_iteration)
      : ctx_(ctx), start_(start), n_(n), on_(on), first_(first_iteration) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary& s) override {
    if (on_) ctx_.Line("fit: start {}/{}  iteration {:3d}  cost {:.6e}", start_, n_, first_ + s.iteration, s.cost);
    return ctx_.Stop() ? ceres::SOLVER_ABORT : ceres::SOLVER_CONTINUE;
  }

 private:
  RunContext& ctx_;
  int start_, n_;
  bool on_;
  int first_;
};

// Ends a solve when a free parameter has sat on a bound for two accepted steps in a row, so the
// active-set loop in SolveLm can hold it there. Ceres projects each LM step onto the box, and
// with a parameter pressed against its bound the projected steps shrink and the solve crawls
// along the bound for tens of iterations; held, the rest converges in a few Gauss-Newton steps.
class BoundWatch final : public ceres::IterationCallback {
 public:
  BoundWatch(const double* u, const std::vector<double>& lo, const std::vector<double>& hi, const std::vector<char>& held)
      : u_(u), lo_(lo), hi_(hi), held_(held), count_(lo.size(), 0) {
    for (size_t j = 0; j < lo.size(); ++j) count_[j] = !held_[j] && AtBound(j) ? 1 : 0;  // a start on a bound counts
  }
  ceres::CallbackReturnType operator()(const ceres::IterationSummary& s) override {
    if (!s.step_is_successful || s.iteration == 0) return ceres::SOLVER_CONTINUE;
    bool stop = false;
    for (size_t j = 0; j < lo_.size(); ++j) {
      count_[j] = !held_[j] && AtBound(j) ? count_[j] + 1 : 0;
      if (count_[j] >= 2) stop = true;
    }
    return stop ? ceres::SOLVER_TERMINATE_SUCCESSFULLY : ceres::SOLVER_CONTINUE;
  }
  bool AtBound(size_t j) const { return AtLower(j) || AtUpper(j); }
  bool AtLower(size_t j) const { return u_[j] - lo_[j] <= 1e-9 * (hi_[j] - lo_[j]); }
  bool AtUpper(size_t j) const { return hi_[j] - u_[j] <= 1e-9 * (hi_[j] - lo_[j]); }

 private:
  const double* u_;
  const std::vector<double>& lo_;
  const std::vector<double>& hi_;
  const std::vector<char>& held_;
  std::vector<int> count_;
};

ceres::CostFunction* MakeCost(const Problem& p, RunContext& ctx, const std::shared_ptr<ResidualCache>& cache,
                              const std::vector<double>* offset) {
  if (!offset && internal::ChooseJacobian(p.config(), internal::JacobianUse::kSolve).plain) {
    ceres::NumericDiffOptions nd;
    nd.relative_step_size = p.fd_step();
    auto* c = new ceres::DynamicNumericDiffCostFunction<PlainFunctor, ceres::CENTRAL>(new PlainFunctor{&p, &ctx},
                                                                                      ceres::TAKE_OWNERSHIP, nd);
    c->AddParameterBlock(p.num_parameters());
    c->SetNumResiduals(p.num_residuals());
    return c;
  }
  return MakeSolveJacobian(p, ctx, cache, offset).release();
}

// What one LM solve minimises and how long it may run: the mode's residuals (SolverConfig's
// limits), or the surrogate's (the linear model plus `offset`) as one step of SolveSurrogate.
struct LmRun {
  const std::vector<double>* offset = nullptr;
  int max_iterations = 100;
  bool progress = true;
  double function_tolerance = 1e-10;
  // A surrogate step's trust region: residuals weight * (u - anchor), so the step shrinks
  // towards the corrected linear model's steepest descent as the weight grows.
  const std::vector<double>* anchor = nullptr;
  double anchor_weight = 0;
};

// weight * (u - anchor), one residual per parameter (LmRun::anchor).
class ProximityCost final : public ceres::CostFunction {
 public:
  ProximityCost(const std::vector<double>& anchor, double weight) : anchor_(anchor), w_(weight) {
    set_num_residuals(static_cast<int>(anchor.size()));
    mutable_parameter_block_sizes()->push_back(static_cast<int>(anchor.size()));
  }
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    const size_t k = anchor_.size();
    for (size_t j = 0; j < k; ++j) residuals[j] = w_ * (parameters[0][j] - anchor_[j]);
    if (jacobians && jacobians[0]) {
      std::fill(jacobians[0], jacobians[0] + k * k, 0.0);
      for (size_t j = 0; j < k; ++j) jacobians[0][j * k + j] = w_;
    }
    return true;
  }

 private:
  const std::vector<double>& anchor_;
  double w_;
};

LmRun ModeRun(const Problem& p) {
  const auto& sc = p.config().solver;
  // relative cost change: the linear model is smooth to ~1e-10; the virtual test's cost
  // carries its integration error (rtol 1e-7 BDF for staged springs, lash and CPAs: cost
  // changes of a few 1e-6 relative are noise there), so time mode stops at 1e-5
  return {nullptr, sc.max_iterations, sc.progress, p.config().mode == EvalMode::Time ? kTimeCostTolerance : 1e-10};
}

// Ceres LM with bounds inside an active-set loop: a solve that ends with parameters on their
// bounds is followed by one with those parameters held (a SubsetManifold), and a held
// parameter whose gradient points back into the box is released again. The loop ends when the
// held set no longer changes (first-order optimality on the box).
// The message of a failed evaluation, for a start's termination message ("" when none).
std::string FailureText(const Problem& p) {
  const auto f = p.first_failure();
  return f ? ": " + f->ToString() : std::string();
}

StartResult SolveLm(const Problem& p, RunContext& ctx, std::vector<double> u, int start, int nstarts, const LmRun& run) {
  const int k = p.num_parameters();
  StartResult r;
  for (int j = 0; j < k; ++j) r.start_si.push_back(p.ToSi(j, u[static_cast<size_t>(j)]));
  const auto lo = p.LowerScaled(), hi = p.UpperScaled();
  auto at_lower = [&](int j) { return u[j] - lo[j] <= 1e-9 * (hi[j] - lo[j]); };
  auto at_upper = [&](int j) { return hi[j] - u[j] <= 1e-9 * (hi[j] - lo[j]); };
  // held: on a bound with the gradient pointing out of the box; skip: on a bound with the
  // gradient pointing in (BoundWatch leaves it alone until the next check)
  std::vector<char> held(static_cast<size_t>(k), 0), skip(static_cast<size_t>(k), 0);
  int iterations = 0;
  const auto cache = std::make_shared<ResidualCache>();
  // KKT on the box from the gradient J^T r at u; false when the model cannot be evaluated.
  auto check_bounds = [&](bool& changed) {
    changed = false;
    std::vector<double> res(static_cast<size_t>(p.num_residuals())), J(res.size() * static_cast<size_t>(k));
    const auto jac = MakeSolveJacobian(p, ctx, cache, run.offset);
    const double* uu = u.data();
    if (!jac->Evaluate(&uu, res.data(), nullptr) || !jac->Jacobian(u.data(), res.data(), J.data())) return false;
    for (int j = 0; j < k; ++j) {
      double g = 0;
      for (size_t i = 0; i < res.size(); ++i) g += J[i * static_cast<size_t>(k) + static_cast<size_t>(j)] * res[i];
      const size_t js = static_cast<size_t>(j);
      const bool outward = (at_lower(j) && g > 0) || (at_upper(j) && g < 0);
      skip[js] = (at_lower(j) || at_upper(j)) && !outward;
      if (outward != static_cast<bool>(held[js])) {
        held[js] = outward;
        changed = true;
      }
    }
    if (run.progress && changed) {
      std::string names;
      for (int j = 0; j < k; ++j) {
        if (held[static_cast<size_t>(j)]) names += (names.empty() ? "" : ", ") + p.parameters()[static_cast<size_t>(j)].name;
      }
      ctx.Line("fit: start {}/{}  held on a bound: {}", start, nstarts, names.empty() ? "none" : names);
    }
    return true;
  };
  bool any_at_bound = false;
  for (int j = 0; j < k; ++j) any_at_bound = any_at_bound || at_lower(j) || at_upper(j);
  bool changed = false;
  if (any_at_bound && !check_bounds(changed)) {
    r.termination = ctx.stopped ? Termination::kUserInterrupt : Termination::kBadStart;
    r.message = ctx.stopped ? std::string("USER_INTERRUPT: stopped before the first iteration")
                            : "the model cannot be evaluated at the start" + FailureText(p);
    r.cost = std::numeric_limits<double>::infinity();
    r.value_si = r.start_si;
    return r;
  }
  ceres::Solver::Summary s;
  bool all_held = false, bounds_failed = false;
  for (int round = 0; round < 2 * k + 2; ++round) {
    std::vector<int> constant;
    for (int j = 0; j < k; ++j) {
      if (held[static_cast<size_t>(j)]) constant.push_back(j);
    }
    if (static_cast<int>(constant.size()) == k) {  // a vertex of the box: nothing left to move
      all_held = true;
      break;
    }
    ceres::Problem::Options po;
    po.cost_function_ownership = ceres::TAKE_OWNERSHIP;
    ceres::Problem problem(po);
    problem.AddResidualBlock(MakeCost(p, ctx, cache, run.offset), nullptr, u.data());
    if (run.anchor) problem.AddResidualBlock(new ProximityCost(*run.anchor, run.anchor_weight), nullptr, u.data());
    if (!constant.empty()) problem.SetManifold(u.data(), new ceres::SubsetManifold(k, constant));
    for (int j = 0; j < k; ++j) {
      problem.SetParameterLowerBound(u.data(), j, lo[static_cast<size_t>(j)]);
      problem.SetParameterUpperBound(u.data(), j, hi[static_cast<size_t>(j)]);
    }
    ceres::Solver::Options o;
    o.minimizer_type = ceres::TRUST_REGION;
    o.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
    o.linear_solver_type = ceres::DENSE_QR;
    o.max_num_iterations = std::max(1, run.max_iterations - iterations);
    o.function_tolerance = run.function_tolerance;
    o.gradient_tolerance = 1e-14;
    o.parameter_tolerance = 1e-8;
    o.num_threads = 1;
    o.logging_type = ceres::SILENT;
    o.update_state_every_iteration = true;  // BoundWatch reads u
    Progress cb(ctx, start, nstarts, run.progress, iterations);
    std::vector<char> unwatched(static_cast<size_t>(k));
    for (size_t j = 0; j < unwatched.size(); ++j) unwatched[j] = held[j] || skip[j];
    BoundWatch watch(u.data(), lo, hi, unwatched);
    o.callbacks.push_back(&cb);
    o.callbacks.push_back(&watch);
    ceres::Solve(o, &problem, &s);
    iterations += std::max(0, static_cast<int>(s.iterations.size()) - 1);
    if (s.termination_type == ceres::FAILURE || s.termination_type == ceres::USER_FAILURE || ctx.stopped) break;
    if (!check_bounds(changed)) {
      bounds_failed = true;
      break;
    }
    // done when the solve ended on its own (not stopped by BoundWatch) with the held set final
    if ((!changed && s.termination_type != ceres::USER_SUCCESS) || iterations >= run.max_iterations) break;
  }
  r.cost = s.final_cost;
  r.converged = s.termination_type == ceres::CONVERGENCE || all_held;
  r.iterations = iterations;
  r.message = all_held ? "CONVERGENCE: every parameter on a bound with the gradient pointing out of the box"
                       : std::string(ceres::TerminationTypeToString(s.termination_type)) + ": " + s.message;
  if (all_held || s.termination_type == ceres::CONVERGENCE) {
    r.termination = Termination::kConverged;
  } else if (ctx.stopped || s.termination_type == ceres::USER_FAILURE) {
    r.termination = Termination::kUserInterrupt;
    r.message = fmt::format("USER_INTERRUPT: stopped after {} iterations", iterations);
  } else if (s.termination_type == ceres::FAILURE) {
    // Ceres fails when the residuals cannot be evaluated at its current point (the start, when
    // no iteration was made)
    const bool at_start = iterations == 0 && p.failed_evaluations() > 0;
    r.termination = at_start ? Termination::kBadStart
                             : (p.failed_evaluations() > 0 ? Termination::kCostFunctionFailed : Termination::kSolverFailure);
    if (at_start) r.message = "the model cannot be evaluated at the start (" + r.message + ")";
    r.message += FailureText(p);
  } else if (bounds_failed) {
    r.termination = Termination::kCostFunctionFailed;
    r.message = "the Jacobian cannot be evaluated for the bound check (" + r.message + ")" + FailureText(p);
  } else if (iterations >= run.max_iterations || s.termination_type == ceres::NO_CONVERGENCE) {
    r.termination = Termination::kIterationLimit;
  } else {
    r.termination = Termination::kNoProgress;  // the active-set loop ran out of rounds
  }
  if (!std::isfinite(r.cost)) r.cost = std::numeric_limits<double>::infinity();
  for (int j = 0; j < k; ++j) r.value_si.push_back(p.ToSi(j, u[static_cast<size_t>(j)]));
  return r;
}

// Time mode, method surrogate (output space mapping): the linear describing-function model,
// corrected by the virtual test's residuals at the current point, is fitted in full with LM
// (milliseconds per evaluation); the virtual test at its optimum is the next point. A step that
// does not lower the time-domain cost is halved (at most three times), then taken from fits
// pulled towards the current point (a trust region); when neither lowers it, LM on the
// time-domain residuals finishes the fit. The fixed point is where
// the linear model's Jacobian is orthogonal to the time-domain residuals, as for LM with
// jacobian: linear, but each step costs one virtual test per point instead of an LM iteration's
// trial steps. Stops at a relative time-domain cost change below kTimeCostTolerance.
StartResult SolveSurrogate(const Problem& p, RunContext& ctx, std::vector<double> u, int start, int nstarts) {
  const auto& sc = p.config().solver;
  const int k = p.num_parameters();
  const size_t n = static_cast<size_t>(p.num_residuals()), nd = static_cast<size_t>(p.num_data_residuals());
  StartResult r;
  for (int j = 0; j < k; ++j) r.start_si.push_back(p.ToSi(j, u[static_cast<size_t>(j)]));
  auto cost_at = [&](const std::vector<double>& x, std::vector<double>& res) -> std::optional<double> {
    if (ctx.Stop() || !p.Residuals(x.data(), res.data(), sc.threads > 1)) return std::nullopt;
    double c = 0;
    for (double v : res) c += v * v;
    return 0.5 * c;
  };
  std::vector<double> rt(n), rl(n), offset(n, 0.0), rc(n);
  const std::optional<double> c0 = cost_at(u, rt);
  if (!c0) {
    r.termination = ctx.stopped ? Termination::kUserInterrupt : Termination::kBadStart;
    r.message = ctx.stopped ? std::string("USER_INTERRUPT: stopped before the first step")
                            : "the model cannot be evaluated at the start" + FailureText(p);
    r.cost = std::numeric_limits<double>::infinity();
    r.value_si = r.start_si;
    return r;
  }
  double cost = *c0;
  if (sc.progress) ctx.Line("fit: start {}/{}  surrogate step {:3d}  cost {:.6e}", start, nstarts, 0, cost);
  r.message = fmt::format("NO_CONVERGENCE: maximum number of surrogate steps reached ({})", sc.max_iterations);
  r.termination = Termination::kIterationLimit;
  int steps = 0;
  for (; steps < sc.max_iterations; ++steps) {
    if (ctx.Stop()) break;
    if (!p.LinearResiduals(u.data(), rl.data())) {
      r.termination = Termination::kCostFunctionFailed;
      r.message = "the linear model cannot be evaluated at the current point" + FailureText(p);
      break;
    }
    for (size_t i = 0; i < nd; ++i) offset[i] = rt[i] - rl[i];  // regularization residuals agree
    const StartResult inner = SolveLm(p, ctx, u, start, nstarts, LmRun{&offset, 200, false, 1e-10});
    if (ctx.stopped) break;
    if (!std::isfinite(inner.cost)) {
      r.termination = Termination::kCostFunctionFailed;
      r.message = "the corrected linear model cannot be evaluated at the current point" + FailureText(p);
      break;
    }
    std::vector<double> target(static_cast<size_t>(k)), cand(static_cast<size_t>(k));
    double step = 0;
    for (int j = 0; j < k; ++j) {
      target[static_cast<size_t>(j)] = p.ToScaled(j, inner.value_si[static_cast<size_t>(j)]);
      step = std::max(step, std::abs(target[static_cast<size_t>(j)] - u[static_cast<size_t>(j)]));
    }
    std::optional<double> c;
    for (double t = 1; t > 0.1; t *= 0.5) {
      for (size_t j = 0; j < cand.size(); ++j) cand[j] = u[j] + t * (target[j] - u[j]);
      c = cost_at(cand, rc);
      if (c && *c < cost) break;
      c.reset();
    }
    // Not along the step: a trust region. The corrected model is fitted again with a growing
    // pull towards the current point (ProximityCost), which turns the step towards its steepest
    // descent, the direction LM with jacobian: linear takes.
    const double w0 = step > 0 ? std::sqrt(2 * cost) / step : 0;
    for (double f = 1; !c && w0 > 0 && f <= 64; f *= 4) {
      if (sc.progress) {
        ctx.Line("fit: start {}/{}  surrogate step {:3d}  no descent along the step: trust region, weight x{:g}", start,
                 nstarts, steps + 1, f);
      }
      const StartResult tr = SolveLm(p, ctx, u, start, nstarts, LmRun{&offset, 200, false, 1e-10, &u, f * w0});
      for (int j = 0; j < k; ++j) cand[static_cast<size_t>(j)] = p.ToScaled(j, tr.value_si[static_cast<size_t>(j)]);
      c = cost_at(cand, rc);
      if (!(c && *c < cost)) c.reset();
    }
    if (ctx.stopped) break;
    if (!c) {
      // No descent along the step nor in the trust region: the corrected linear model no
      // longer points downhill on the time-domain cost (or cannot move, e.g. where its modal
      // terms jump). LM on the time-domain residuals takes over for the remaining iterations
      // and decides convergence.
      const double predicted = (cost - inner.cost) / cost;
      const int left = sc.max_iterations - steps;
      if (sc.progress) {
        ctx.Line("fit: start {}/{}  surrogate step {:3d}  stalled (step {:.2e}, predicted decrease {:.2e}): LM for the "
                 "remaining {} iterations",
                 start, nstarts, steps + 1, step, predicted, left);
      }
      LmRun run = ModeRun(p);
      run.max_iterations = left;
      StartResult lm = SolveLm(p, ctx, u, start, nstarts, run);
      lm.start_si = r.start_si;
      lm.iterations += steps;
      lm.message = fmt::format("{} surrogate steps, then LM: {}", steps, lm.message);
      return lm;
    }
    const double rel = (cost - *c) / cost;
    u = cand;
    rt.swap(rc);
    cost = *c;
    if (sc.progress) ctx.Line("fit: start {}/{}  surrogate step {:3d}  cost {:.6e}", start, nstarts, steps + 1, cost);
    if (rel < kTimeCostTolerance) {
      r.message = fmt::format("CONVERGENCE: relative time-domain cost change {:.2e} <= {:.0e}", rel, kTimeCostTolerance);
      r.converged = true;
      r.termination = Termination::kConverged;
      ++steps;
      break;
    }
  }
  if (ctx.stopped && !r.converged) {
    r.termination = Termination::kUserInterrupt;
    r.message = fmt::format("USER_INTERRUPT: stopped after {} surrogate steps", steps);
  }
  r.cost = cost;
  r.iterations = steps;
  for (int j = 0; j < k; ++j) r.value_si.push_back(p.ToSi(j, u[static_cast<size_t>(j)]));
  return r;
}

// "NLOPT_MAXEVAL_REACHED" for NLOPT_MAXEVAL_REACHED.
std::string NloptResultName(nlopt_result r) {
  const char* s = nlopt_result_to_string(r);
  return s ? std::string("NLOPT_") + s : fmt::format("NLOPT_RESULT_{}", static_cast<int>(r));
}

// An nlopt_opt handle, destroyed with its owner; every set-up call is checked (a negative
// result throws std::runtime_error naming the call and the result).
class NloptHandle {
 public:
  NloptHandle(nlopt_algorithm alg, unsigned n) : opt_(nlopt_create(alg, n)) {
    if (!opt_) {
      throw std::runtime_error(fmt::format("fit: global search: nlopt_create({}, {}) failed", nlopt_algorithm_name(alg), n));
    }
  }
  ~NloptHandle() { nlopt_destroy(opt_); }
  NloptHandle(const NloptHandle&) = delete;
  NloptHandle& operator=(const NloptHandle&) = delete;
  nlopt_opt get() const { return opt_; }
  static void Check(nlopt_result r, const char* call) {
    if (r < 0) throw std::runtime_error(fmt::format("fit: global search: {} failed: {}", call, NloptResultName(r)));
  }

 private:
  nlopt_opt opt_;
};

struct NloptData {
  const Problem* p;
  RunContext* ctx;
  nlopt_opt opt;
  std::vector<double> r;
};

// Never throws across the C boundary: a failed evaluation costs 1e30 (and is recorded by the
// Problem), a stop request ends the search with NLOPT_FORCED_STOP.
double NloptObjective(unsigned n, const double* x, double* grad, void* data) {
  (void)n;
  auto* d = static_cast<NloptData*>(data);
  (void)grad;  // derivative-free algorithms only
  if (d->ctx->Stop()) {
    nlopt_force_stop(d->opt);
    return 1e30;
  }
  bool ok = false;
  try {
    ok = d->p->Residuals(x, d->r.data());
  } catch (...) {
    ok = false;
  }
  if (!ok) return 1e30;
  double c = 0;
  for (double v : d->r) c += v * v;
  return 0.5 * c;
}

struct GlobalResult {
  std::vector<double> x;
  nlopt_result result = NLOPT_FAILURE;
  double cost = 0;
};

GlobalResult GlobalSearch(const Problem& p, RunContext& ctx) {
  const auto& sc = p.config().solver;
  nlopt_algorithm alg = NLOPT_GN_CRS2_LM;
  if (sc.global == GlobalAlgorithm::Isres) alg = NLOPT_GN_ISRES;
  if (sc.global == GlobalAlgorithm::Mlsl) alg = NLOPT_G_MLSL_LDS;
  if (sc.global == GlobalAlgorithm::Direct) alg = NLOPT_GN_DIRECT_L;
  const unsigned k = static_cast<unsigned>(p.num_parameters());
  nlopt_srand(sc.seed);
  NloptHandle opt(alg, k);
  std::vector<double> lo = p.LowerScaled(), hi = p.UpperScaled(), x = p.InitialScaled();
  NloptHandle::Check(nlopt_set_lower_bounds(opt.get(), lo.data()), "nlopt_set_lower_bounds");
  NloptHandle::Check(nlopt_set_upper_bounds(opt.get(), hi.data()), "nlopt_set_upper_bounds");
  NloptData d{&p, &ctx, opt.get(), std::vector<double>(static_cast<size_t>(p.num_residuals()))};
  NloptHandle::Check(nlopt_set_min_objective(opt.get(), NloptObjective, &d), "nlopt_set_min_objective");
  NloptHandle::Check(nlopt_set_maxeval(opt.get(), sc.global_max_evaluations), "nlopt_set_maxeval");
  std::optional<NloptHandle> local;  // nlopt_set_local_optimizer copies it
  if (alg == NLOPT_G_MLSL_LDS) {
    local.emplace(NLOPT_LN_BOBYQA, k);
    NloptHandle::Check(nlopt_set_xtol_rel(local->get(), 1e-6), "nlopt_set_xtol_rel (local)");
    NloptHandle::Check(nlopt_set_maxeval(local->get(), std::max(50, sc.global_max_evaluations / 20)), "nlopt_set_maxeval (local)");
    NloptHandle::Check(nlopt_set_local_optimizer(opt.get(), local->get()), "nlopt_set_local_optimizer");
  }
  GlobalResult g;
  double f = 0;
  g.result = nlopt_optimize(opt.get(), x.data(), &f);
  g.cost = f;
  if (sc.progress) ctx.Line("fit: global {}: {} ({}), cost {:.6e}", ToString(sc.global), static_cast<int>(g.result), NloptResultName(g.result), f);
  // a failed search (but not a merely roundoff-limited one) leaves the initial values as start 1
  if (g.result < 0 && g.result != NLOPT_ROUNDOFF_LIMITED) x = p.InitialScaled();
  g.x = std::move(x);
  return g;
}

}  // namespace

namespace internal {

JacobianChoice ChooseJacobian(const CalibConfig& config, JacobianUse use) {
  const SolverConfig& sc = config.solver;
  const bool time = config.mode == EvalMode::Time;
  JacobianChoice j;
  switch (use) {
    case JacobianUse::kSolve:
      j.plain = sc.jacobian == JacobianKind::Plain;
      j.linear_model = time && sc.jacobian == JacobianKind::Linear;
      break;
    case JacobianUse::kSurrogate:
      j.linear_model = true;
      break;
    case JacobianUse::kStatistics:
      j.linear_model = time && (sc.jacobian == JacobianKind::Linear || sc.method == SolverMethod::Surrogate);
      j.central = true;
      return j;
  }
  j.central = sc.differences == Differences::Default ? time && !j.linear_model : sc.differences == Differences::Central;
  return j;
}

const char* JacobianModelName(const CalibConfig& config) {
  return config.mode == EvalMode::Time && !ChooseJacobian(config, JacobianUse::kStatistics).linear_model ? "time" : "linear";
}

}  // namespace internal

std::vector<std::vector<double>> LatinHypercube(int n, const std::vector<double>& lo, const std::vector<double>& hi,
                                                std::uint64_t seed) {
  std::mt19937_64 g(seed);
  const size_t d = lo.size();
  std::vector<std::vector<double>> out(static_cast<size_t>(n), std::vector<double>(d));
  for (size_t j = 0; j < d; ++j) {
    std::vector<int> perm(static_cast<size_t>(n));
    std::iota(perm.begin(), perm.end(), 0);
    for (int i = n - 1; i > 0; --i) {  // Fisher-Yates with our own uniform mapping
      const int r = static_cast<int>(Uniform01(g) * (i + 1));
      std::swap(perm[static_cast<size_t>(i)], perm[static_cast<size_t>(std::min(r, i))]);
    }
    for (int i = 0; i < n; ++i) {
      const double t = (perm[static_cast<size_t>(i)] + Uniform01(g)) / n;
      out[static_cast<size_t>(i)][j] = lo[j] + t * (hi[j] - lo[j]);
    }
  }
  return out;
}

CalibConfig PolishCalibConfig(const CalibConfig& config, const Problem& fitted, const FitResult& result) {
  CalibConfig c = config;
  c.mode = EvalMode::Time;
  c.polish = {};
  if (!config.polish.bands.empty()) c.bands = config.polish.bands;
  c.initial_from.clear();
  c.initial_si.clear();
  for (size_t j = 0; j < fitted.parameters().size(); ++j) c.initial_si.emplace_back(fitted.parameters()[j].name, result.value_si[j]);
  c.solver.jacobian = config.polish.jacobian;
  c.solver.method = config.polish.method;
  c.solver.max_iterations = config.polish.max_iterations;
  c.solver.multistart = 1;
  c.solver.global = GlobalAlgorithm::None;
  c.solver.include_initial = true;
  c.solver.differences = Differences::Default;
  c.solver.fd_step = 0;
  if (config.polish.objective) c.objective = *config.polish.objective;
  // held parameters and tables leave the free set; the polish's model carries their fitted
  // values (FittedModel)
  auto held = [&](const std::string& path) {
    return std::find(config.polish.hold.begin(), config.polish.hold.end(), path) != config.polish.hold.end();
  };
  std::erase_if(c.parameters, [&](const ParameterConfig& pc) { return held(pc.path); });
  std::erase_if(c.tables, [&](const TableConfig& tc) { return held(tc.prefix); });
  std::erase_if(c.initial_si, [&](const auto& nv) {
    return std::none_of(c.parameters.begin(), c.parameters.end(), [&](const ParameterConfig& pc) { return pc.path == nv.first; }) &&
           std::none_of(c.tables.begin(), c.tables.end(), [&](const TableConfig& tc) { return nv.first.rfind(tc.prefix + "[", 0) == 0; });
  });
  if (c.parameters.empty() && c.tables.empty()) {
    throw std::invalid_argument(config.source + ": polish: hold: every free parameter is held; nothing to polish");
  }
  return c;
}

models::Model FittedModel(const Problem& fitted, const FitResult& result) {
  models::Model m = fitted.model();
  const std::vector<double>& v = result.full_params_si.empty() ? fitted.model().parameters.values() : result.full_params_si;
  for (int i = 0; i < m.parameters.size(); ++i) m.parameters.SetByIndex(i, v[static_cast<size_t>(i)]);
  return m;
}

const char* TerminationName(Termination t) {
  switch (t) {
    case Termination::kConverged: return "CONVERGED";
    case Termination::kIterationLimit: return "ITERATION_LIMIT";
    case Termination::kCostFunctionFailed: return "COST_FUNCTION_FAILED";
    case Termination::kNoProgress: return "NO_PROGRESS";
    case Termination::kUserInterrupt: return "USER_INTERRUPT";
    case Termination::kBadStart: return "BAD_START";
    case Termination::kSolverFailure: return "SOLVER_FAILURE";
  }
  return "SOLVER_FAILURE";
}

std::string FitSummary::BriefReport() const { return fmt::format("{}: {}", TerminationName(termination), message); }

FitResult RunFit(const Problem& p, FitObserver* observer) {
  const auto t0 = std::chrono::steady_clock::now();
  const auto& sc = p.config().solver;
  p.reset_evaluations();
  p.clear_failures();
  RunContext ctx;
  ctx.observer = observer;
  ctx.progress = sc.progress && observer != nullptr;
  const int k = p.num_parameters();
  FitResult fr;
  // failures of every phase (global search, each start) add up; the first one is kept
  auto collect_failures = [&] {
    fr.summary.failed_evaluations += p.failed_evaluations();
    if (!fr.summary.first_failure) {
      if (const auto f = p.first_failure()) fr.summary.first_failure = f->ToString();
    }
    p.clear_failures();
  };
  std::vector<std::vector<double>> starts;
  if (sc.global != GlobalAlgorithm::None) {
    GlobalResult g = GlobalSearch(p, ctx);
    fr.summary.nlopt_result = NloptResultName(g.result);
    fr.summary.nlopt_cost = g.cost;
    collect_failures();
    starts.push_back(std::move(g.x));
  } else if (sc.include_initial) {
    starts.push_back(p.InitialScaled());
  }
  const int n_lhs = sc.multistart - static_cast<int>(starts.size());
  if (n_lhs > 0) {
    for (auto& s : LatinHypercube(n_lhs, p.LowerScaled(), p.UpperScaled(), sc.seed)) starts.push_back(std::move(s));
  }
  if (starts.empty()) starts.push_back(p.InitialScaled());
  for (size_t s = 0; s < starts.size() && !ctx.Stop(); ++s) {
    const int si = static_cast<int>(s + 1), ns = static_cast<int>(starts.size());
    fr.starts.push_back(sc.method == SolverMethod::Surrogate ? SolveSurrogate(p, ctx, starts[s], si, ns)
                                                 : SolveLm(p, ctx, starts[s], si, ns, ModeRun(p)));
    collect_failures();
  }
  if (fr.starts.empty()) {  // stopped before the first start
    StartResult st;
    for (int j = 0; j < k; ++j) st.start_si.push_back(p.ToSi(j, starts[0][static_cast<size_t>(j)]));
    st.value_si = st.start_si;
    st.cost = std::numeric_limits<double>::infinity();
    st.termination = Termination::kUserInterrupt;
    st.message = "USER_INTERRUPT: stopped before the first start";
    fr.starts.push_back(st);
  }
  // best: lowest cost among converged starts, else lowest cost
  int best = 0;
  for (size_t s = 1; s < fr.starts.size(); ++s) {
    const auto& a = fr.starts[s];
    const auto& b = fr.starts[static_cast<size_t>(best)];
    if ((a.converged && !b.converged) || (a.converged == b.converged && a.cost < b.cost)) best = static_cast<int>(s);
  }
  fr.best_start = best;
  const StartResult& b = fr.starts[static_cast<size_t>(best)];
  fr.value_si = b.value_si;
  fr.cost = b.cost;
  fr.converged = b.converged;
  fr.termination = b.message;
  fr.summary.termination = b.termination;
  fr.summary.message = b.message;
  if (fr.starts.size() > 1) {
    fr.summary.message = fmt::format("start {}/{}: {}", best + 1, fr.starts.size(), b.message);
  }
  std::vector<double> u(static_cast<size_t>(k));
  for (int j = 0; j < k; ++j) u[static_cast<size_t>(j)] = p.ToScaled(j, fr.value_si[static_cast<size_t>(j)]);
  fr.full_params_si = p.FullParams(u.data());
  fr.n = p.num_data_residuals();
  fr.k = k;
  if (ctx.stopped) {
    // stopped: the best point so far, without the statistics (in time mode they cost another
    // virtual test per point)
    fr.converged = false;
    fr.summary.termination = Termination::kUserInterrupt;
    fr.summary.message = fmt::format("USER_INTERRUPT: stopped by the caller during start {}/{} (best so far: start {}, cost {:.6e})",
                                     fr.starts.size(), starts.size(), best + 1, fr.cost);
    fr.std_error_si.assign(static_cast<size_t>(k), std::numeric_limits<double>::quiet_NaN());
    fr.correlation = Eigen::MatrixXd::Identity(k, k);
    fr.rms_error_db = std::numeric_limits<double>::quiet_NaN();
    fr.rms_error_db_per_point.assign(p.points().size(), std::numeric_limits<double>::quiet_NaN());
    fr.aic = fr.bic = std::numeric_limits<double>::quiet_NaN();
    fr.evaluations = p.evaluations();
    fr.linear_evaluations = p.linear_evaluations();
    fr.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return fr;
  }
  // ---- residual statistics
  const int n_all = p.num_residuals();
  std::vector<double> r(static_cast<size_t>(n_all)), J(static_cast<size_t>(n_all) * k);
  // the standard errors' Jacobian (internal::ChooseJacobian)
  const internal::JacobianChoice jc = internal::ChooseJacobian(p.config(), internal::JacobianUse::kStatistics);
  ParallelFdCost cost(p, sc.threads, jc.central, jc.linear_model);
  // The model TTFRF of every point at the optimum, once (in time mode a whole virtual test per
  // point), for the residuals, the rms errors and the modal rows.
  const int np = static_cast<int>(p.points().size());
  std::vector<std::optional<models::Ttfrf>> tt(static_cast<size_t>(np));
  // a point that fails is recorded and left out; the others still run
  ParallelFor(static_cast<size_t>(np), sc.threads, [&](size_t pi) {
    try {
      tt[pi] = p.ModelTtfrf(fr.full_params_si, static_cast<int>(pi));
    } catch (const std::exception& e) {
      p.RecordFailure(static_cast<int>(pi), fr.full_params_si, e.what());
    }
  });
  bool ok = true;
  for (int pi = 0; pi < np; ++pi) {
    ok = ok && tt[static_cast<size_t>(pi)] && p.PointResidualsFrom(*tt[static_cast<size_t>(pi)], pi, r.data());
  }
  if (ok) p.RegularizationResiduals(u.data(), r.data());
  ok = ok && cost.Jacobian(u.data(), r.data(), J.data());
  fr.n = p.num_data_residuals();
  fr.k = k;
  for (int i = 0; i < fr.n; ++i) fr.rss += r[static_cast<size_t>(i)] * r[static_cast<size_t>(i)];
  const double msr = std::max(fr.rss / std::max(fr.n, 1), 1e-300);
  fr.aic = fr.n * std::log(msr) + 2.0 * k;
  fr.bic = fr.n * std::log(msr) + k * std::log(static_cast<double>(std::max(fr.n, 1)));
  // ---- rms dB error and modal rows
  double sum_all = 0;
  size_t cnt_all = 0;
  for (int pi = 0; pi < static_cast<int>(p.points().size()); ++pi) {
    const auto& pt = p.points()[static_cast<size_t>(pi)];
    ModalRow row;
    row.id = pt.id;
    row.speed_rpm = pt.speed_rpm;
    row.fn_test_Hz = pt.fn_test_Hz;
    row.zeta_test = pt.zeta_test;
    if (tt[static_cast<size_t>(pi)]) {
      const models::Ttfrf& t = *tt[static_cast<size_t>(pi)];
      double s = 0;
      for (size_t i = 0; i < t.magnitude.size(); ++i) {
        const double e = 20 * std::log10(t.magnitude[i]) - pt.measured_db[i];
        s += e * e;
      }
      sum_all += s;
      cnt_all += t.magnitude.size();
      fr.rms_error_db_per_point.push_back(std::sqrt(s / static_cast<double>(t.magnitude.size())));
      const PointModal m = p.ModalOf(pt, t.magnitude);
      row.fn_model_Hz = m.fn_Hz;
      row.zeta_model = m.zeta;
    } else {
      fr.rms_error_db_per_point.push_back(std::numeric_limits<double>::quiet_NaN());
    }
    if (row.fn_test_Hz && row.fn_model_Hz) row.fn_error_pct = 100 * (*row.fn_model_Hz / *row.fn_test_Hz - 1);
    if (row.zeta_test && row.zeta_model) row.zeta_error_pct = 100 * (*row.zeta_model / *row.zeta_test - 1);
    const auto& tg = p.config().targets;
    row.fn_pass = row.fn_error_pct && std::abs(*row.fn_error_pct) <= tg.fn_pct;
    row.zeta_pass = row.zeta_error_pct && std::abs(*row.zeta_error_pct) <= tg.zeta_pct;
    fr.modal.push_back(row);
  }
  fr.rms_error_db = cnt_all ? std::sqrt(sum_all / static_cast<double>(cnt_all)) : 0;
  // ---- covariance from the SVD of J (scaled coordinates), rank deficiency kept explicit
  fr.std_error_si.assign(static_cast<size_t>(k), std::numeric_limits<double>::quiet_NaN());
  fr.correlation = Eigen::MatrixXd::Identity(k, k);
  const auto& ps = p.parameters();
  const auto lo = p.LowerScaled(), hi = p.UpperScaled();
  for (int j = 0; j < k; ++j) {
    const double span = hi[static_cast<size_t>(j)] - lo[static_cast<size_t>(j)];
    if (u[static_cast<size_t>(j)] - lo[static_cast<size_t>(j)] < 1e-6 * span) {
      fr.warnings.push_back(fmt::format("{} is at its lower bound", ps[static_cast<size_t>(j)].name));
    } else if (hi[static_cast<size_t>(j)] - u[static_cast<size_t>(j)] < 1e-6 * span) {
      fr.warnings.push_back(fmt::format("{} is at its upper bound", ps[static_cast<size_t>(j)].name));
    }
  }
  if (ok) {
    const Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> Jm(J.data(), n_all, k);
    Eigen::JacobiSVD<Eigen::MatrixXd> svd(Jm, Eigen::ComputeThinV);
    const Eigen::VectorXd sv = svd.singularValues();
    const Eigen::MatrixXd V = svd.matrixV();
    for (int i = 0; i < sv.size(); ++i) fr.singular_values.push_back(sv[i]);
    const double smax = sv.size() ? sv[0] : 0;
    const double s2 = n_all > k ? 2 * fr.cost / (n_all - k) : 0.0;
    Eigen::MatrixXd Cu = Eigen::MatrixXd::Zero(k, k);
    std::vector<char> unidentified(static_cast<size_t>(k), 0);
    for (int i = 0; i < sv.size(); ++i) {
      const double rel = smax > 0 ? sv[i] / smax : 0;
      if (rel > 1e-10) {
        Cu += V.col(i) * V.col(i).transpose() * (s2 / (sv[i] * sv[i]));
      } else {
        for (int j = 0; j < k; ++j) {
          if (std::abs(V(j, i)) > 0.1) unidentified[static_cast<size_t>(j)] = 1;
        }
      }
      if (rel < 1e-3 || i == sv.size() - 1) {
        std::string dir;
        for (int j = 0; j < k; ++j) {
          if (std::abs(V(j, i)) > 0.2) dir += fmt::format(" {:+.2f} {}", V(j, i), ps[static_cast<size_t>(j)].name);
        }
        if (rel < 1e-3) {
          fr.warnings.push_back(fmt::format("weakly identified direction (singular value {:.2e} of the largest):{}", rel, dir));
        }
      }
    }
    for (int j = 0; j < k; ++j) {
      const double d = p.DsiDu(j, u[static_cast<size_t>(j)]);
      if (!unidentified[static_cast<size_t>(j)]) fr.std_error_si[static_cast<size_t>(j)] = std::sqrt(std::max(Cu(j, j), 0.0)) * d;
    }
    for (int a = 0; a < k; ++a) {
      for (int c = 0; c < k; ++c) {
        const double den = std::sqrt(Cu(a, a) * Cu(c, c));
        fr.correlation(a, c) = a == c ? 1.0 : (den > 0 ? Cu(a, c) / den : 0.0);
      }
    }
    for (int a = 0; a < k; ++a) {
      for (int c = a + 1; c < k; ++c) {
        if (std::abs(fr.correlation(a, c)) > 0.95) {
          fr.warnings.push_back(fmt::format("{} and {} are correlated (r = {:+.3f})", ps[static_cast<size_t>(a)].name,
                                            ps[static_cast<size_t>(c)].name, fr.correlation(a, c)));
        }
      }
    }
  } else {
    fr.warnings.push_back("the Jacobian could not be evaluated at the optimum; no uncertainty");
  }
  if (const auto f = p.first_failure(); f && !ok) {
    fr.warnings.push_back("the statistics at the optimum could not be evaluated: " + f->ToString());
  }
  collect_failures();
  fr.evaluations = p.evaluations();
  fr.linear_evaluations = p.linear_evaluations();
  fr.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return fr;
}

}  // namespace ttfit::calibration
