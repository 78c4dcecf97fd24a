// The calibration workflow (fit.hpp): warm start and held parameters, both problems checked
// before solving, the linear fit, the time-domain polish, one summary.
#include "estimation/calibration/fit.hpp"

#include "models/model_writer.hpp"
#include "models/units.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <functional>
#include <sstream>
#include <stdexcept>

namespace ttfit::calibration {
void HoldInConfig(CalibConfig& config, const FreeParameter& fp) {
  if (fp.table_x) {  // a knot: held like a fixed_knots entry (by its speed, in rad/s)
    const std::string prefix = fp.name.substr(0, fp.name.rfind('['));
    for (auto& tc : config.tables) {
      if (tc.prefix == prefix) tc.fixed_knots.push_back(fmt::format("{:.17g} rad/s", *fp.table_x));
    }
  } else {
    std::erase_if(config.parameters, [&](const ParameterConfig& pc) { return pc.path == fp.name; });
  }
}

namespace {

// The starting point of `problem` as a FitResult: every free parameter at its start value.
FitResult AtStart(const Problem& problem) {
  FitResult r;
  for (const auto& fp : problem.parameters()) r.value_si.push_back(fp.initial_si);
  const std::vector<double> u0 = problem.InitialScaled();
  r.full_params_si = problem.FullParams(u0.data());
  return r;
}

// The configuration and model of `config` with `hold` removed from the free set: every free
// parameter keeps its start value from `full` (the problem with everything free), held ones in
// the model, the others as initial_si (so initial_from is resolved already).
std::pair<CalibConfig, models::Model> HoldAtStart(const CalibConfig& config, const Problem& full,
                                                  const std::vector<std::string>& hold) {
  CalibConfig c = config;
  const FitResult at_start = AtStart(full);
  std::vector<std::string> free_names;
  for (const auto& fp : full.parameters()) free_names.push_back(fp.name);
  for (const auto& h : hold) {
    const bool is_param = std::any_of(c.parameters.begin(), c.parameters.end(), [&](const auto& pc) { return pc.path == h; });
    const bool is_table = std::any_of(c.tables.begin(), c.tables.end(), [&](const auto& tc) { return tc.prefix == h; });
    const auto free = std::find_if(full.parameters().begin(), full.parameters().end(),
                                   [&](const FreeParameter& fp) { return fp.name == h; });
    if (is_table) {
      std::erase_if(c.tables, [&](const TableConfig& tc) { return tc.prefix == h; });
    } else if (free != full.parameters().end() && (is_param || free->table_x)) {
      HoldInConfig(c, *free);
    } else {
      throw std::invalid_argument(fmt::format("{}: fit options: hold: '{}' is not a free parameter, knot or fitted table "
                                              "(free: {})",
                                              config.source, h, fmt::join(free_names, ", ")));
    }
  }
  if (c.parameters.empty() && c.tables.empty()) {
    throw std::invalid_argument(fmt::format("{}: fit options: hold: every free parameter is held; nothing to fit", config.source));
  }
  c.initial_from.clear();
  c.initial_si.clear();
  for (const auto& fp : full.parameters()) {
    if (std::find(hold.begin(), hold.end(), fp.name) == hold.end()) c.initial_si.emplace_back(fp.name, fp.initial_si);
  }
  // initial_si of a knot of a wholly held table, or of a held knot, is not free any more
  std::erase_if(c.initial_si, [&](const auto& nv) {
    const auto& n = nv.first;
    const bool param = std::any_of(c.parameters.begin(), c.parameters.end(), [&](const auto& pc) { return pc.path == n; });
    bool knot = false;
    for (const auto& tc : c.tables) knot = knot || n.rfind(tc.prefix + "[", 0) == 0;
    return !param && !knot;
  });
  return {std::move(c), FittedModel(full, at_start)};
}

// The linear stage's problem, checked together with the polish's (from the start values), and
// what the polish needs later: every input rule is applied before anything is solved.
struct Prepared {
  CalibConfig cfg;
  std::unique_ptr<const Problem> problem;
  data::Dataset polish_dataset;  // kept for the polish's problem
  int polish_parameters = 0;
};

// Every free parameter must have a place in the model file for fitted_model.yaml: a derived
// value, or a default the writer cannot insert, is refused now (bad input) instead of after a
// fit of minutes. The writer is run on the start values with every free value moved slightly
// inside its bounds, so each of them must be written.
void CheckFittedValuesCanBeWritten(const Problem& problem) {
  const std::vector<double> u0 = problem.InitialScaled();
  std::vector<double> values = problem.FullParams(u0.data());
  for (const auto& fp : problem.parameters()) {
    const double v = values[static_cast<size_t>(fp.index)];
    const double step = std::max(std::abs(v), std::abs(fp.upper_si - fp.lower_si)) * 1e-6;
    values[static_cast<size_t>(fp.index)] = v + step <= fp.upper_si ? v + step : v - step;
    for (int k : fp.shared_indices) values[static_cast<size_t>(k)] = values[static_cast<size_t>(fp.index)];
  }
  for (int b = 0; b < problem.num_builds(); ++b) {
    const CalibConfig& cfg = problem.build_config(b);
    const std::optional<std::string> text = ModelFileText(cfg);
    if (!text) continue;  // the model came from elsewhere (a test's text); nothing to write back into
    try {
      (void)models::WriteParameterValues(*text, cfg.model_path, problem.BuildParams(values, b));
    } catch (const std::runtime_error& e) {
      throw std::invalid_argument(fmt::format("{}: a fitted value could not be written into fitted_model.yaml: {}",
                                              cfg.source, e.what()));
    }
  }
}

Prepared Prepare(const CalibConfig& config, models::Model model, data::Dataset dataset, const FitOptions& options) {
  Prepared p;
  CalibConfig& cfg = p.cfg;
  cfg = config;
  // warm start: after initial_from and the CALIB's initial values (Problem applies initial_si last)
  for (const auto& nv : options.initial_si) cfg.initial_si.push_back(nv);
  if (!options.hold.empty()) {
    const Problem full(cfg, model, dataset);  // every input rule, with everything free
    auto [held_cfg, held_model] = HoldAtStart(cfg, full, options.hold);
    cfg = std::move(held_cfg);
    model = std::move(held_model);
  }
  const bool polish = cfg.polish.enabled;
  p.problem = std::make_unique<const Problem>(cfg, polish ? model : std::move(model), polish ? dataset : std::move(dataset));
  CheckFittedValuesCanBeWritten(*p.problem);
  // the polish's problem is checked before the linear fit runs, too (from the start values)
  if (polish) {
    const FitResult at_start = AtStart(*p.problem);
    const Problem check(PolishCalibConfig(cfg, *p.problem, at_start), FittedModel(*p.problem, at_start), dataset);
    p.polish_parameters = static_cast<int>(check.parameters().size());
    p.polish_dataset = std::move(dataset);
  }
  return p;
}

// A joint calibration's linear problem, and, with a polish, what the polish needs later: each
// build's dataset and plan (BuildInput without its model). The polish's problem is checked from
// the start values before anything is solved, as for a single build.
struct PreparedJoint {
  std::unique_ptr<const Problem> problem;
  std::vector<BuildInput> polish_inputs;
  int polish_parameters = 0;
};

// Each build of the fitted joint `problem` at `result`'s values, with its dataset and plan from
// `inputs` (one per build).
std::vector<BuildInput> FittedBuilds(const Problem& problem, const FitResult& result, std::vector<BuildInput> inputs) {
  for (int b = 0; b < problem.num_builds(); ++b) inputs.at(static_cast<size_t>(b)).model = FittedBuildModel(problem, result, b);
  return inputs;
}

PreparedJoint PrepareJoint(const CalibConfig& config, std::vector<BuildInput> builds, const FitOptions& options) {
  if (!options.hold.empty()) {
    throw std::invalid_argument(fmt::format("{}: fit options: hold: not available for a joint calibration (builds:)", config.source));
  }
  CalibConfig cfg = config;
  for (const auto& nv : options.initial_si) cfg.initial_si.push_back(nv);
  PreparedJoint p;
  if (cfg.polish.enabled) {
    for (const auto& b : builds) p.polish_inputs.push_back({models::Model{}, b.dataset, b.plan});
  }
  p.problem = std::make_unique<const Problem>(cfg, std::move(builds));
  CheckFittedValuesCanBeWritten(*p.problem);
  if (cfg.polish.enabled) {
    const FitResult at_start = AtStart(*p.problem);
    const Problem check(PolishCalibConfig(cfg, *p.problem, at_start), FittedBuilds(*p.problem, at_start, p.polish_inputs));
    p.polish_parameters = static_cast<int>(check.parameters().size());
  }
  return p;
}

// The linear stage, then (when `make_polish` is set and the linear stage was not interrupted)
// the time-domain polish from its optimum, on the problem make_polish builds from it.
FitOutcome RunStages(std::unique_ptr<const Problem> problem,
                     const std::function<std::unique_ptr<const Problem>(const Problem&, const FitResult&)>& make_polish,
                     FitObserver* observer) {
  FitOutcome out;
  FitResult r = RunFit(*problem, observer);
  if (!make_polish || r.summary.termination == Termination::kUserInterrupt) {
    out.summary = r.summary;
    out.problem = std::move(problem);
    out.result = std::move(r);
    return out;
  }
  if (observer) observer->OnLinearStageDone(*problem, r);
  std::unique_ptr<const Problem> tp = make_polish(*problem, r);
  FitResult rt = RunFit(*tp, observer);
  out.summary = rt.summary;
  out.summary.message = "time-domain polish: " + rt.summary.message;
  out.summary.failed_evaluations += r.summary.failed_evaluations;
  if (!out.summary.first_failure) out.summary.first_failure = r.summary.first_failure;
  if (out.summary.nlopt_result.empty()) {
    out.summary.nlopt_result = r.summary.nlopt_result;
    out.summary.nlopt_cost = r.summary.nlopt_cost;
  }
  out.linear_problem = std::move(problem);
  out.linear_result = std::move(r);
  out.problem = std::move(tp);
  out.result = std::move(rt);
  return out;
}

}  // namespace

FitCheck CheckFit(const CalibConfig& config, std::vector<BuildInput> builds, const FitOptions& options) {
  const PreparedJoint p = PrepareJoint(config, std::move(builds), options);
  FitCheck c;
  c.parameters = static_cast<int>(p.problem->parameters().size());
  c.points = static_cast<int>(p.problem->points().size());
  c.residuals = p.problem->num_residuals();
  c.polish = config.polish.enabled;
  c.polish_parameters = p.polish_parameters;
  return c;
}

FitOutcome Fit(const CalibConfig& config, std::vector<BuildInput> builds, const FitOptions& options, FitObserver* observer) {
  PreparedJoint p = PrepareJoint(config, std::move(builds), options);
  std::function<std::unique_ptr<const Problem>(const Problem&, const FitResult&)> polish;
  if (config.polish.enabled) {
    polish = [&](const Problem& linear, const FitResult& r) {
      return std::make_unique<const Problem>(PolishCalibConfig(linear.config(), linear, r),
                                             FittedBuilds(linear, r, std::move(p.polish_inputs)));  // called once
    };
  }
  return RunStages(std::move(p.problem), polish, observer);
}

FitCheck CheckFit(const CalibConfig& config, models::Model model, data::Dataset dataset, const FitOptions& options) {
  const Prepared p = Prepare(config, std::move(model), std::move(dataset), options);
  FitCheck c;
  c.parameters = static_cast<int>(p.problem->parameters().size());
  c.points = static_cast<int>(p.problem->points().size());
  c.residuals = p.problem->num_residuals();
  c.polish = p.cfg.polish.enabled;
  c.polish_parameters = p.polish_parameters;
  return c;
}

FitOutcome Fit(const CalibConfig& config, models::Model model, data::Dataset dataset, const FitOptions& options,
               FitObserver* observer) {
  Prepared prepared = Prepare(config, std::move(model), std::move(dataset), options);
  std::function<std::unique_ptr<const Problem>(const Problem&, const FitResult&)> polish;
  if (prepared.cfg.polish.enabled) {
    polish = [&](const Problem& linear, const FitResult& r) {
      return std::make_unique<const Problem>(PolishCalibConfig(prepared.cfg, linear, r), FittedModel(linear, r),
                                             std::move(prepared.polish_dataset));
    };
  }
  return RunStages(std::move(prepared.problem), polish, observer);
}

void WriteFitOutputs(const std::string& dir, const FitOutcome& outcome) {
  if (outcome.polished()) {
    WriteFitOutputs(dir, *outcome.problem, outcome.result, {outcome.linear_problem.get(), &*outcome.linear_result});
  } else {
    WriteFitOutputs(dir, *outcome.problem, outcome.result);
  }
}

}  // namespace ttfit::calibration
