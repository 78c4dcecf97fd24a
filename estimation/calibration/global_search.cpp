// NLopt global search (internal/global_search.hpp).
#include "estimation/calibration/internal/global_search.hpp"
#include "estimation/nlopt_handle.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <optional>
#include <stdexcept>

namespace ttfit::calibration::internal {

std::string NloptResultName(nlopt_result r) { return estimation::NloptResultText(r); }

namespace {

using estimation::NloptHandle;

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

}  // namespace

GlobalResult GlobalSearch(const Problem& p, RunContext& ctx) {
  const auto& sc = p.config().solver;
  nlopt_algorithm alg = NLOPT_GN_CRS2_LM;
  if (sc.global == GlobalAlgorithm::Isres) alg = NLOPT_GN_ISRES;
  if (sc.global == GlobalAlgorithm::Mlsl) alg = NLOPT_G_MLSL_LDS;
  if (sc.global == GlobalAlgorithm::Direct) alg = NLOPT_GN_DIRECT_L;
  const unsigned k = static_cast<unsigned>(p.num_parameters());
  nlopt_srand(sc.seed);
  const NloptHandle opt(alg, k, "fit: global search");
  std::vector<double> lo = p.LowerScaled(), hi = p.UpperScaled(), x = p.InitialScaled();
  opt.Check(nlopt_set_lower_bounds(opt.get(), lo.data()), "nlopt_set_lower_bounds");
  opt.Check(nlopt_set_upper_bounds(opt.get(), hi.data()), "nlopt_set_upper_bounds");
  NloptData d{&p, &ctx, opt.get(), std::vector<double>(static_cast<size_t>(p.num_residuals()))};
  opt.Check(nlopt_set_min_objective(opt.get(), NloptObjective, &d), "nlopt_set_min_objective");
  opt.Check(nlopt_set_maxeval(opt.get(), sc.global_max_evaluations), "nlopt_set_maxeval");
  std::optional<NloptHandle> local;  // nlopt_set_local_optimizer copies it
  if (alg == NLOPT_G_MLSL_LDS) {
    local.emplace(NLOPT_LN_BOBYQA, k, "fit: global search");
    local->Check(nlopt_set_xtol_rel(local->get(), 1e-6), "nlopt_set_xtol_rel (local)");
    local->Check(nlopt_set_maxeval(local->get(), std::max(50, sc.global_max_evaluations / 20)), "nlopt_set_maxeval (local)");
    opt.Check(nlopt_set_local_optimizer(opt.get(), local->get()), "nlopt_set_local_optimizer");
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

}  // namespace ttfit::calibration::internal
