// Time mode, method surrogate: output space mapping steps (internal/surrogate.hpp).
#include "estimation/calibration/internal/surrogate.hpp"

#include "estimation/calibration/internal/lm_bounded.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <string>
#include <utility>

namespace ttfit::calibration::internal {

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
    return FailedStart(p, ctx, std::move(r), "USER_INTERRUPT: stopped before the first step");
  }
  double cost = *c0;
  if (sc.progress) ctx.Line("fit: start {}/{}  surrogate step {:3d}  cost {:.6e}", start, nstarts, 0, cost);
  r.message = fmt::format("NO_CONVERGENCE: maximum number of surrogate steps reached ({})", sc.max_iterations);
  r.termination = Termination::kIterationLimit;
  int steps = 0;
  // LM on the time-domain residuals (with the mode's Jacobian) after `done` steps, from u and
  // its residuals rt, for the remaining iterations: it decides convergence where the space
  // mapping cannot. `step` numbers the step the message is about.
  const auto hand_over = [&](int step, int done, const std::string& why) {
    const int left = std::max(1, sc.max_iterations - done);
    if (sc.progress) {
      ctx.Line("fit: start {}/{}  surrogate step {:3d}  {}: LM for the remaining {} iterations", start, nstarts, step, why,
               left);
    }
    LmRun run = ModeRun(p);
    run.max_iterations = left;
    run.start_residuals = &rt;
    StartResult lm = SolveLm(p, ctx, u, start, nstarts, run);
    lm.start_si = r.start_si;
    lm.iterations += done;
    lm.message = fmt::format("{} surrogate steps, then LM: {}", done, lm.message);
    return lm;
  };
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
      return hand_over(steps + 1, steps, fmt::format("stalled (step {:.2e}, predicted decrease {:.2e})", step, predicted));
    }
    const double rel = (cost - *c) / cost;
    u = cand;
    rt.swap(rc);
    cost = *c;
    if (sc.progress) ctx.Line("fit: start {}/{}  surrogate step {:3d}  cost {:.6e}", start, nstarts, steps + 1, cost);
    if (rel < kTimeCostTolerance) {
      // A small decrease is where the space mapping ends, but it ends there also on a plateau
      // of its own (the linear model's Jacobian is not the time model's: damper_cpa_locked's
      // steps fell to 5e-7 at a cost 8000 times the optimum's), so LM confirms or goes on
      // (with at least one iteration, also after the last step).
      return hand_over(steps + 1, steps + 1, fmt::format("cost change {:.2e} <= {:.0e}", rel, kTimeCostTolerance));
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

}  // namespace ttfit::calibration::internal
