// Finite-difference Jacobians of a fit: which one each stage uses (ChooseJacobian) and the
// parallel differences with reuse (ParallelFdCost; internal/jacobian.hpp).
#include "estimation/calibration/internal/jacobian.hpp"

#include "common/parallel_for.hpp"

#include <atomic>
#include <cmath>

namespace ttfit::calibration::internal {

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

bool ParallelFdCost::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  const double* u = parameters[0];
  if (ctx_ && ctx_->Stop()) return false;
  const size_t k = static_cast<size_t>(p_.num_parameters()), n = static_cast<size_t>(p_.num_residuals());
  const bool want_jacobian = jacobians && jacobians[0];
  // The points' solved states at u, for the Jacobian's columns to start from (kept with the
  // residuals in the cache: Ceres asks for the Jacobian at a point it evaluated before).
  std::vector<models::MultiToneState> states;
  const std::vector<models::MultiToneState>* base = nullptr;
  bool hit = false;
  if (offset_) {
    if (!p_.LinearResiduals(u, residuals)) return false;
    for (size_t i = 0; i < offset_->size(); ++i) residuals[i] += (*offset_)[i];
  } else if (cache_ && cache_->Get(u, residuals)) {
    hit = true;
    if (!cache_->states.empty()) base = &cache_->states;
  } else {
    if (!p_.Residuals(u, residuals, threads_ > 1, linear_ ? nullptr : &states)) return false;
    if (cache_) {
      cache_->Put(u, residuals, k, n, std::move(states));
      base = &cache_->states;
    } else {
      base = &states;
    }
    if (base->empty()) base = nullptr;
  }
  if (!want_jacobian) return true;
  // the same point's Jacobian again (the line search's, then the step's): computed once
  if (hit && cache_->J.size() == n * k) {
    std::copy(cache_->J.begin(), cache_->J.end(), jacobians[0]);
    return true;
  }
  if (!Jacobian(u, residuals, jacobians[0], base)) return false;
  if (cache_ && !offset_) cache_->J.assign(jacobians[0], jacobians[0] + n * k);
  return true;
}

bool ParallelFdCost::Jacobian(const double* u, const double* r_mode, double* J,
                              const std::vector<models::MultiToneState>* base) const {
  const int k = p_.num_parameters(), n = p_.num_residuals();
  const double* r0 = r_mode;
  std::vector<double> r_lin;
  std::vector<models::MultiToneState> lin_states;
  if (linear_) {  // the linear model's residuals at u, and its states for the columns
    r_lin.assign(static_cast<size_t>(n), 0.0);
    const std::vector<double> full = p_.FullParams(u);
    lin_states.resize(p_.points().size());
    for (int pt = 0; pt < static_cast<int>(p_.points().size()); ++pt) {
      if (!p_.PointResiduals(full, pt, r_lin.data(), /*linear=*/true, nullptr, &lin_states[static_cast<size_t>(pt)])) {
        return false;
      }
    }
    base = &lin_states;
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
    const models::MultiToneState* from = base ? &(*base)[static_cast<size_t>(t.pt)] : nullptr;
    if (!p_.PointResiduals(t.plus ? fp[js] : fm[js], t.pt, t.plus ? rp[js].data() : rm[js].data(), linear_, from)) ok = false;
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

// The LM solve's finite-difference Jacobian (ChooseJacobian): of the surrogate when
// `offset` is given, else of the mode's residuals.
std::unique_ptr<ParallelFdCost> MakeSolveJacobian(const Problem& p, RunContext& ctx, std::shared_ptr<ResidualCache> cache,
                                                  const std::vector<double>* offset) {
  const JacobianChoice j = ChooseJacobian(p.config(), offset ? JacobianUse::kSurrogate : JacobianUse::kSolve);
  return std::make_unique<ParallelFdCost>(p, p.config().solver.threads, j.central, j.linear_model, std::move(cache), offset,
                                          &ctx);
}

}  // namespace ttfit::calibration::internal
