// A fit's driver (RunFit): the NLopt global search and/or seeded Latin-hypercube multistart,
// LM or surrogate steps per start, the best start, then the statistics at its optimum; the
// polish's set-up (PolishCalibConfig, FittedModel). The pieces live beside it:
// jacobian.cpp (finite-difference Jacobians), lm_bounded.cpp (LM with the active set),
// surrogate.cpp, global_search.cpp and statistics.cpp (internal/*.hpp).
#include "estimation/calibration/calibration.hpp"

#include "estimation/calibration/internal/global_search.hpp"
#include "estimation/calibration/internal/lm_bounded.hpp"
#include "estimation/calibration/internal/run_context.hpp"
#include "estimation/calibration/internal/statistics.hpp"
#include "estimation/calibration/internal/surrogate.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numeric>
#include <random>

namespace ttfit::calibration {
namespace {

using internal::ComputeStatistics;
using internal::GlobalResult;
using internal::GlobalSearch;
using internal::ModeRun;
using internal::NloptResultName;
using internal::RunContext;
using internal::SolveLm;
using internal::SolveSurrogate;

double Uniform01(std::mt19937_64& g) { return static_cast<double>(g() >> 11) * (1.0 / 9007199254740992.0); }

}  // namespace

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
  c.polish.periodic = config.polish.periodic;  // the time-mode evaluator reads it
  if (!config.polish.bands.empty()) {
    c.bands = config.polish.bands;
    for (auto& b : c.builds) b.bands = config.polish.bands;  // a joint polish's bands are every build's
  }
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
  if (config.polish.objective) {
    c.objective = *config.polish.objective;
    if (c.objective.track.empty()) c.objective.track = config.objective.track;  // compare's modes, no fit term
    for (auto& b : c.builds) {  // a joint polish's objective is every build's (tracked modes kept)
      if (!b.objective) continue;
      const auto track = b.objective->track;
      b.objective = *config.polish.objective;
      if (b.objective->track.empty()) b.objective->track = track;
    }
  }
  // tracked modes outside the polish's bands have no tone there (the fit's Problem checked them)
  auto drop_outside = [](ObjectiveConfig& o, const std::vector<modal::FrequencyBand>& bands) {
    std::erase_if(o.track, [&](const ObjectiveConfig::TrackedBand& t) { return !modal::OverlapsAny(t.band, bands); });
  };
  for (auto& b : c.builds) {  // a build with bands of its own: the CALIB's objective, checked against them
    if (!b.objective && !b.bands.empty()) b.objective = c.objective;
    if (b.objective) drop_outside(*b.objective, b.bands.empty() ? c.bands : b.bands);
  }
  drop_outside(c.objective, c.bands);
  // held parameters and tables leave the free set; the polish's model carries their fitted
  // values (FittedModel)
  auto held = [&](const std::string& path) {
    return std::find(config.polish.hold.begin(), config.polish.hold.end(), path) != config.polish.hold.end();
  };
  std::erase_if(c.parameters, [&](const ParameterConfig& pc) { return held(pc.path); });
  std::erase_if(c.tables, [&](const TableConfig& tc) { return held(tc.prefix); });
  std::erase_if(c.initial_si, [&](const auto& nv) {
    const std::string name = c.builds.empty() ? nv.first : nv.first.substr(0, nv.first.find('@'));  // joint: "path@build"
    return std::none_of(c.parameters.begin(), c.parameters.end(), [&](const ParameterConfig& pc) { return pc.path == name; }) &&
           std::none_of(c.tables.begin(), c.tables.end(), [&](const TableConfig& tc) { return name.rfind(tc.prefix + "[", 0) == 0; });
  });
  if (c.parameters.empty() && c.tables.empty()) {
    throw std::invalid_argument(config.source + ": polish: hold: every free parameter is held; nothing to polish");
  }
  for (const auto& b : c.builds) {  // a joint polish: each build keeps something free
    if (std::none_of(c.parameters.begin(), c.parameters.end(), [&](const ParameterConfig& pc) { return InBuild(pc.builds, b.name); }) &&
        std::none_of(c.tables.begin(), c.tables.end(), [&](const TableConfig& tc) { return InBuild(tc.builds, b.name); })) {
      throw std::invalid_argument(fmt::format("{}: polish: hold: leaves build '{}' nothing free to polish; hold less, or "
                                              "polish that build with a CALIB of its own",
                                              config.source, b.name));
    }
  }
  return c;
}

models::Model FittedModel(const Problem& fitted, const FitResult& result) {
  if (fitted.joint()) throw std::logic_error(fitted.config().source + ": FittedModel of a joint calibration: use FittedBuildModel");
  return FittedBuildModel(fitted, result, 0);
}

models::Model FittedBuildModel(const Problem& fitted, const FitResult& result, int b) {
  models::Model m = fitted.build_model(b);
  if (result.full_params_si.empty()) return m;
  const std::vector<double> v = fitted.BuildParams(result.full_params_si, b);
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
    fr.model_ttfrf.assign(p.points().size(), std::nullopt);
    fr.aic = fr.bic = std::numeric_limits<double>::quiet_NaN();
    fr.evaluations = p.evaluations();
    fr.linear_evaluations = p.linear_evaluations();
    fr.times = p.evaluation_times();
    fr.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return fr;
  }
  fr.warnings = p.warnings();
  ComputeStatistics(p, u, fr);
  collect_failures();
  fr.evaluations = p.evaluations();
  fr.linear_evaluations = p.linear_evaluations();
  fr.times = p.evaluation_times();
  fr.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return fr;
}

}  // namespace ttfit::calibration
