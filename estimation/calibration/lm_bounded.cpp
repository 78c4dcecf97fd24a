// Ceres LM with bounds inside an active-set loop (internal/lm_bounded.hpp).
#include "estimation/calibration/internal/lm_bounded.hpp"

#include "estimation/calibration/internal/jacobian.hpp"

#include <ceres/ceres.h>
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <string>
#include <utility>

namespace ttfit::calibration::internal {
namespace {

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
  if (!offset && ChooseJacobian(p.config(), JacobianUse::kSolve).plain) {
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

}  // namespace

LmRun ModeRun(const Problem& p) {
  const auto& sc = p.config().solver;
  // relative cost change: the linear model is smooth to ~1e-10; the virtual test's cost
  // carries its integration error (rtol 1e-7 BDF for staged springs, lash and CPAs: cost
  // changes of a few 1e-6 relative are noise there), so time mode stops at 1e-5
  return {nullptr, sc.max_iterations, sc.progress, p.config().mode == EvalMode::Time ? kTimeCostTolerance : 1e-10};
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
  if (run.start_residuals && run.start_residuals->size() == static_cast<size_t>(p.num_residuals())) {
    cache->Put(u.data(), run.start_residuals->data(), static_cast<size_t>(k), run.start_residuals->size());
  }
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
    return FailedStart(p, ctx, std::move(r), "USER_INTERRUPT: stopped before the first iteration");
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

}  // namespace ttfit::calibration::internal
