#include "estimation/diagnosis/diagnose.hpp"

#include "common/parallel_for.hpp"
#include "common/provenance.hpp"
#include "common/yaml_patch.hpp"
#include "estimation/signal/test_plan.hpp"
#include "estimation/virtual_test/virtual_test.hpp"
#include "models/assembly.hpp"
#include "models/linear.hpp"
#include "models/model_loader.hpp"
#include "models/model_writer.hpp"
#include "models/units.hpp"

#include <fmt/core.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <mutex>
#include <set>
#include <sstream>
#include <stdexcept>

namespace ttfit::diagnosis {
namespace {

namespace fs = std::filesystem;
using calibration::CalibConfig;
using calibration::Termination;

double Seconds(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

std::string ReadText(const std::string& path, const std::string& what) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::invalid_argument(fmt::format("{}: cannot read the {}", path, what));
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// A fit that could not even start or evaluate its model: nothing to score.
bool FitFailed(const calibration::FitSummary& s) {
  return s.termination == Termination::kBadStart || s.termination == Termination::kCostFunctionFailed ||
         s.termination == Termination::kSolverFailure || s.termination == Termination::kUserInterrupt;
}

Figures FiguresOf(const calibration::FitResult& r, const calibration::Problem& p) {
  Figures f;
  try {
    for (int i = 0; i < static_cast<int>(p.points().size()); ++i) {
      const auto& pt = p.points()[static_cast<size_t>(i)];
      const models::Ttfrf t = p.ModelTtfrf(r.full_params_si, i);
      std::vector<double> res(pt.frequency_Hz.size());
      for (size_t k = 0; k < res.size(); ++k) res[k] = 20 * std::log10(t.magnitude[k]) - pt.measured_db[k];
      f.tone_Hz.push_back(pt.frequency_Hz);
      f.residual_db.push_back(std::move(res));
    }
  } catch (const std::exception&) {
    f.tone_Hz.clear();  // a fitted model that fails now has no map; its figures stand
    f.residual_db.clear();
  }
  f.cost = r.cost;
  f.rss = r.rss;
  f.bic = r.bic;
  f.rms_db = r.rms_error_db;
  f.n = r.n;
  f.k = r.k;
  f.rms_db_per_point = r.rms_error_db_per_point;
  f.modal = r.modal;
  f.summary = r.summary;
  return f;
}

// Diagnosis fits in the linear mode only, quietly.
void ForDiagnosis(CalibConfig& c, int threads) {
  c.mode = calibration::EvalMode::Linear;
  c.polish.enabled = false;
  c.solver.progress = false;
  c.solver.threads = std::max(1, threads);
}

std::string FormatValue(double si, const std::string& unit, models::Quantity q) {
  const double v = unit.empty() ? si : models::FromSi(si, unit, q);
  return fmt::format("{:.4g}", v);
}

std::string WithUnit(double si, const std::string& unit, models::Quantity q) {
  return FormatValue(si, unit, q) + (unit.empty() ? "" : " " + unit);
}

// Sentences about fitted values far from what the CALIB expects of them: more than 3 prior
// sigmas from a prior, or (no prior) more than 5 times or less than a fifth of the start value.
std::vector<std::string> Suspicious(const Stage& st) {
  std::vector<std::string> out;
  for (size_t j = 0; j < st.fitted_si.size(); ++j) {
    const auto& [name, v] = st.fitted_si[j];
    const auto& fp = st.parameters[j];
    const std::string& unit = fp.user_unit;
    const auto q = fp.quantity;
    if (fp.prior_mean_si && fp.prior_sigma_si && *fp.prior_sigma_si > 0) {
      const double z = (v - *fp.prior_mean_si) / *fp.prior_sigma_si;
      if (std::abs(z) > 3) {
        out.push_back(fmt::format("{} = {} lies {:+.1f} prior sigmas from its prior {}", name, WithUnit(v, unit, q), z,
                                  WithUnit(*fp.prior_mean_si, unit, q)));
      }
    } else if (!fp.table_x && fp.initial_si > 0 && v > 0) {
      const double ratio = v / fp.initial_si;
      if (ratio > 5 || ratio < 0.2) {
        out.push_back(fmt::format("{} = {} is {:.3g} times its start value {}", name, WithUnit(v, unit, q), ratio,
                                  WithUnit(fp.initial_si, unit, q)));
      }
    }
  }
  return out;
}

void AddEffectParameters(CalibConfig& cfg, const Candidate& c) {
  const std::string where = fmt::format("diagnosis: {} on {}", c.effect, c.target);
  if (c.replaces_parameter) cfg.parameters.erase(cfg.parameters.begin() + *c.replaces_parameter);
  for (const auto& p : c.parameters) {
    if (p.table) {
      if (c.replaces_table && cfg.tables[static_cast<size_t>(*c.replaces_table)].prefix == p.path) {
        // the re-knotted table: every knot fitted, within the effect's range
        auto& t = cfg.tables[static_cast<size_t>(*c.replaces_table)];
        t.fixed_knots.clear();
        t.lower = p.lower, t.upper = p.upper, t.scale = p.scale;
        continue;
      }
      calibration::TableConfig t;
      t.prefix = p.path;
      t.lower = p.lower, t.upper = p.upper, t.scale = p.scale, t.monotone = p.monotone, t.where = where;
      cfg.tables.push_back(t);
    } else {
      calibration::ParameterConfig pc;
      pc.path = p.path;
      pc.lower = p.lower, pc.upper = p.upper, pc.scale = p.scale, pc.where = where;
      cfg.parameters.push_back(pc);
    }
  }
}

// The stage's optimum as the candidate's start, for every parameter both fit (a re-knotted
// table's knots are new: they start from the model text's values).
calibration::FitOptions WarmStart(const Stage& st, const Candidate& c) {
  calibration::FitOptions o;
  std::string replaced, replaced_parameter;
  if (c.replaces_table) replaced = st.config.tables[static_cast<size_t>(*c.replaces_table)].prefix + "[";
  if (c.replaces_parameter) replaced_parameter = st.config.parameters[static_cast<size_t>(*c.replaces_parameter)].path;
  for (const auto& [name, v] : st.fitted_si) {
    if (!replaced.empty() && name.rfind(replaced, 0) == 0) continue;
    if (name == replaced_parameter) continue;
    o.initial_si.emplace_back(name, v);
  }
  return o;
}

bool Near(double a, double b, double span) { return std::abs(a - b) <= 1e-4 * std::max(span, 1e-300); }

// Where the candidate's improvement lands: the point and feature whose error falls most.
std::string WhereItLands(const Figures& before, const Figures& after) {
  std::string best;
  double gain = 0;
  for (size_t i = 0; i < before.modal.size() && i < after.modal.size(); ++i) {
    const auto& b = before.modal[i];
    const auto& a = after.modal[i];
    const auto consider = [&](const std::optional<double>& eb, const std::optional<double>& ea, const char* what) {
      if (!eb || !ea) return;
      const double g = std::abs(*eb) - std::abs(*ea);
      if (g > gain) {
        gain = g;
        best = fmt::format("{} error at {:.0f} rpm {:+.1f} % -> {:+.1f} %", what, b.speed_rpm, *eb, *ea);
      }
    };
    consider(b.fn_error_pct, a.fn_error_pct, "fn");
    consider(b.zeta_error_pct, a.zeta_error_pct, "zeta");
  }
  size_t worst = 0;
  double drop = 0;
  for (size_t i = 0; i < before.rms_db_per_point.size() && i < after.rms_db_per_point.size(); ++i) {
    const double d = before.rms_db_per_point[i] - after.rms_db_per_point[i];
    if (d > drop) drop = d, worst = i;
  }
  std::string rms;
  if (drop > 0 && worst < before.modal.size()) {
    rms = fmt::format("rms falls most at {:.0f} rpm ({:.2f} -> {:.2f} dB)", before.modal[worst].speed_rpm,
                      before.rms_db_per_point[worst], after.rms_db_per_point[worst]);
  }
  if (best.empty()) return rms;
  return rms.empty() ? best : best + "; " + rms;
}

struct Extracted {
  std::vector<EffectValue> values;
  std::vector<int> indices;  // into the problem's parameters
  int scalar_on_bound = 0, knots = 0, knots_on_bound = 0, knots_at_upper = 0;
};

// The candidate's own parameters in a fitted problem.
Extracted ExtractValues(const Candidate& c, const calibration::Problem& p, const calibration::FitResult& r) {
  Extracted ex;
  for (const auto& ep : c.parameters) {
    for (size_t j = 0; j < p.parameters().size(); ++j) {
      const auto& fp = p.parameters()[j];
      if (!(fp.name == ep.path || (ep.table && fp.name.rfind(ep.path + "[", 0) == 0))) continue;
      EffectValue v;
      v.path = fp.name;
      v.value_si = r.value_si[j];
      v.std_error_si = r.std_error_si[j];
      v.baseline_si = ep.table ? fp.initial_si : ep.baseline_si;  // a knot: its start (the old law)
      if (fp.table_x) v.knot_rpm = *fp.table_x / models::kRpmToRadPerS;
      v.unit = ep.unit;
      v.quantity = ep.quantity;
      const double span = fp.upper_si - fp.lower_si;
      const bool at_lower = Near(v.value_si, fp.lower_si, span), at_upper = Near(v.value_si, fp.upper_si, span);
      v.on_bound = at_lower || at_upper;
      if (ep.table) {
        ++ex.knots;
        ex.knots_on_bound += v.on_bound ? 1 : 0;
        ex.knots_at_upper += at_upper ? 1 : 0;
      } else {
        ex.scalar_on_bound += v.on_bound ? 1 : 0;
      }
      ex.values.push_back(v);
      ex.indices.push_back(static_cast<int>(j));
    }
  }
  return ex;
}

std::string ValuesText(const std::vector<EffectValue>& values) {
  std::string out;
  for (const auto& v : values) out += (out.empty() ? "" : ", ") + v.path + " = " + v.Text();
  return out;
}

// Did a CALIB parameter absorb the effect? The CALIB parameter most correlated with the
// effect's parameters, and the candidate refitted with it held at its start value.
void CheckAbsorbed(const Stage& st, const data::Dataset& dataset, const CalibConfig& cfg, const models::Model& model,
                   const calibration::Problem& p,
                   const calibration::FitResult& r, const Extracted& ex, const DiagnoseOptions& options, Scored& s) {
  const int k = static_cast<int>(p.parameters().size());
  if (r.correlation.rows() != k) return;
  int best = -1;
  double best_r = 0;
  for (int e : ex.indices) {
    for (int q = 0; q < k; ++q) {
      if (std::find(ex.indices.begin(), ex.indices.end(), q) != ex.indices.end()) continue;
      if (p.parameters()[static_cast<size_t>(q)].table_x) continue;  // a knot: tables are the speed_friction effect's
      const double rq = r.correlation(e, q);
      if (std::isfinite(rq) && std::abs(rq) > std::abs(best_r)) best_r = rq, best = q;
    }
  }
  if (best < 0 || std::abs(best_r) < options.absorbed_r) return;
  const std::string q = p.parameters()[static_cast<size_t>(best)].name;
  s.correlated_with = q;
  s.correlation = best_r;
  // q's start value in the CALIB (the nominal the fit moved it from)
  std::optional<double> nominal;
  for (size_t i = 0; i < st.fitted_si.size(); ++i) {
    if (st.fitted_si[i].first == q) nominal = st.parameters[i].initial_si;
  }
  if (!nominal) return;
  calibration::FitOptions o = WarmStart(st, s.candidate);
  for (auto& [name, v] : o.initial_si) {
    if (name == q) v = *nominal;
  }
  o.hold = {q};
  try {
    calibration::FitOutcome held =
        calibration::Fit(cfg, model, dataset, o);
    if (FitFailed(held.summary)) return;
    s.held_rss = held.result.rss;
    s.held_values = ExtractValues(s.candidate, *held.problem, held.result).values;
    s.held_full_params_si = held.result.full_params_si;
    const auto& fq = p.parameters()[static_cast<size_t>(best)];
    double fitted_q = 0;
    for (const auto& [name, v] : st.fitted_si) {
      if (name == q) fitted_q = v;
    }
    // as good, with the effect's size resolved (each value at least twice its standard error)
    const bool resolved = std::all_of(s.held_values.begin(), s.held_values.end(), [](const EffectValue& v) {
      return std::isfinite(v.std_error_si) && std::abs(v.value_si - v.baseline_si) > 2 * v.std_error_si;
    });
    if (resolved && !s.held_values.empty() && held.result.rss <= 1.02 * std::min(r.rss, st.figures.rss)) {
      s.absorbed = fmt::format(
          "{} (fitted {}, start {}) may have absorbed {} on {}: with it held at its start value and {} the fit "
          "is as good (RSS {:.4g}, against {:.4g} with {} free); the data cannot tell the two apart (r = {:+.2f})",
          q, WithUnit(fitted_q, fq.user_unit, fq.quantity), WithUnit(*nominal, fq.user_unit, fq.quantity),
          s.candidate.effect, s.candidate.target,
          ValuesText(s.held_values), held.result.rss, st.figures.rss, q, best_r);
    }
  } catch (const std::exception&) {
    // the held variant cannot be fitted: nothing to say about absorption
  }
}

Scored Evaluate(const Stage& st, const Candidate& c, const data::Dataset& dataset, const DiagnoseOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  Scored s;
  s.candidate = c;
  try {
    CalibConfig cfg = st.config;
    ForDiagnosis(cfg, 1);
    cfg.solver.multistart = std::max(1, options.multistart);
    cfg.solver.global = calibration::GlobalAlgorithm::None;
    cfg.solver.include_initial = true;  // start 1: the calibrated optimum (WarmStart)
    cfg.initial_from.clear();           // the stage's optimum replaces a previous fit.json
    AddEffectParameters(cfg, c);
    cfg.model_text = c.model_text;
    const models::Model m = models::LoadModelFromString(c.model_text, st.model_source);
    calibration::FitOutcome out = calibration::Fit(cfg, m, dataset, WarmStart(st, c));
    if (FitFailed(out.summary)) {
      s.failure = out.summary.BriefReport();
      s.seconds = Seconds(t0);
      return s;
    }
    const auto& r = out.result;
    const auto& p = *out.problem;
    s.evaluated = true;
    s.figures = FiguresOf(r, p);
    s.delta_bic = r.bic - st.figures.bic;
    // on the data residuals only: an effect that replaces a CALIB parameter with a prior must not
    // gain by dropping that prior's penalty
    s.cost_reduction = st.figures.rss > 0 ? 1 - r.rss / st.figures.rss : 0;
    s.full_params_si = r.full_params_si;
    for (size_t j = 0; j < p.parameters().size(); ++j) s.fitted_si.emplace_back(p.parameters()[j].name, r.value_si[j]);
    const Extracted ex = ExtractValues(c, p, r);
    s.values = ex.values;
    const int scalar_on_bound = ex.scalar_on_bound, knots = ex.knots, knots_on_bound = ex.knots_on_bound,
              knots_at_upper = ex.knots_at_upper;
    if (scalar_on_bound > 0) {
      s.implausible = "fitted onto a bound of its range";
    } else if (knots > 0 && (knots_on_bound == knots || knots_at_upper > 0)) {
      s.implausible = knots_at_upper > 0 ? "a knot is fitted onto the range's upper bound" : "every knot is on a bound";
    } else if (s.cost_reduction <= 0) {
      s.implausible = "does not lower the misfit";
    }
    CheckAbsorbed(st, dataset, cfg, m, p, r, ex, options, s);
    // correlated with a CALIB parameter: not identifiable when the correlation is exact or the
    // effect's size is not resolved next to it (each value within two standard errors of "none")
    const bool unresolved = std::any_of(s.values.begin(), s.values.end(), [](const EffectValue& v) {
      return !std::isfinite(v.std_error_si) || std::abs(v.value_si - v.baseline_si) <= 2 * v.std_error_si;
    });
    if (!s.correlated_with.empty() && s.implausible.empty() &&
        (std::abs(s.correlation) >= 0.999 || unresolved || !s.absorbed.empty())) {
      s.implausible = fmt::format("not identifiable next to {} (r = {:+.3f}{})", s.correlated_with, s.correlation,
                                  s.absorbed.empty() ? "" : "; held at its start value, the fit is as good");
    }
    s.plausible = s.implausible.empty();
    s.problem = std::shared_ptr<const calibration::Problem>(std::move(out.problem));
  } catch (const std::exception& e) {
    s.failure = e.what();
  }
  s.seconds = Seconds(t0);
  return s;
}

std::string ValuesText(const Scored& s) { return ValuesText(s.values); }

}  // namespace

std::string SeparatingTest(const Scored& a, const Scored& b) {
  if (!a.problem || !b.problem) return "";
  const auto& pa = *a.problem;
  const auto& pb = *b.problem;
  struct Trial {
    double rpm, amplitude, rms, peak, peak_Hz;
    std::string kind;
  };
  std::optional<Trial> best;
  double tested = 0;
  const auto rms_diff = [&](const calibration::PointData& pt, const models::OperatingPoint& op, double* peak,
                            double* peak_Hz) {
    const models::Assembly aa(*pa.model().network, a.full_params_si, op);
    const models::Assembly ab(*pb.model().network, b.full_params_si, op);
    const auto ta = models::ComputeTtfrf(aa, pt.frequency_Hz);
    const auto tb = models::ComputeTtfrf(ab, pt.frequency_Hz);
    double sum = 0;
    *peak = 0;
    for (size_t i = 0; i < pt.frequency_Hz.size(); ++i) {
      const double d = 20 * std::log10(ta.magnitude[i] / tb.magnitude[i]);
      sum += d * d;
      if (std::abs(d) > std::abs(*peak)) *peak = d, *peak_Hz = pt.frequency_Hz[i];
    }
    return std::sqrt(sum / std::max<size_t>(1, pt.frequency_Hz.size()));
  };
  const auto& points = pa.points();
  for (const auto& pt : points) {
    double peak = 0, peak_Hz = 0;
    try {
      tested = std::max(tested, rms_diff(pt, pt.op, &peak, &peak_Hz));
      for (double factor : {0.25, 0.5, 2.0, 4.0}) {
        models::OperatingPoint op = pt.op;
        op.amplitude_Nm *= factor;
        const double d = rms_diff(pt, op, &peak, &peak_Hz);
        if (!best || d > best->rms) {
          best = Trial{pt.speed_rpm, op.amplitude_Nm, d, peak, peak_Hz, fmt::format("{:g}x the dynamic torque", factor)};
        }
      }
      // a speed beyond the tested ones
      models::OperatingPoint op = pt.op;
      op.speed_rad_s *= 1.25;
      const double d = rms_diff(pt, op, &peak, &peak_Hz);
      if (!best || d > best->rms) {
        best = Trial{pt.speed_rpm * 1.25, op.amplitude_Nm, d, peak, peak_Hz, "a speed beyond the campaign's"};
      }
    } catch (const std::exception&) {
      continue;  // an operating point the models cannot be evaluated at is no test to propose
    }
  }
  if (!best || best->rms < 2 * tested || best->rms < 0.01) {
    return fmt::format("no test at other amplitudes (x0.25 ... x4) or speeds (x1.25) separates them: their "
                       "predictions differ by at most {:.2f} dB rms there",
                       best ? best->rms : 0.0);
  }
  return fmt::format("a test with {} ({:.3g} Nm at {:.0f} rpm) separates them: their predictions differ by {:.2f} dB "
                     "rms over the band ({:+.2f} dB at {:.2f} Hz), against {:.2f} dB at the tested conditions",
                     best->kind, best->amplitude, best->rpm, best->rms, best->peak, best->peak_Hz, tested);
}

namespace {

nlohmann::json FiguresJson(const Figures& f, const std::vector<std::string>& ids) {
  using nlohmann::json;
  json j = {{"cost", f.cost}, {"rss", f.rss}, {"bic", f.bic}, {"rms_error_db", f.rms_db}, {"n", f.n}, {"k", f.k},
            {"termination", calibration::TerminationName(f.summary.termination)}, {"message", f.summary.message}};
  json pts = json::array();
  for (size_t i = 0; i < f.modal.size(); ++i) {
    const auto& m = f.modal[i];
    const auto opt = [](const std::optional<double>& v) { return v ? json(*v) : json(nullptr); };
    pts.push_back({{"id", i < ids.size() ? ids[i] : m.id},
                   {"speed_rpm", m.speed_rpm},
                   {"rms_error_db", i < f.rms_db_per_point.size() ? json(f.rms_db_per_point[i]) : json(nullptr)},
                   {"fn_test_Hz", opt(m.fn_test_Hz)},
                   {"fn_model_Hz", opt(m.fn_model_Hz)},
                   {"fn_error_pct", opt(m.fn_error_pct)},
                   {"zeta_test", opt(m.zeta_test)},
                   {"zeta_model", opt(m.zeta_model)},
                   {"zeta_error_pct", opt(m.zeta_error_pct)}});
    if (i < f.residual_db.size()) {
      pts.back()["tones_Hz"] = f.tone_Hz[i];
      json res = json::array();
      for (double v : f.residual_db[i]) res.push_back(std::isfinite(v) ? json(v) : json(nullptr));
      pts.back()["residual_db"] = res;
    }
  }
  j["points"] = pts;
  return j;
}

std::string RelativeTo(const std::string& path, const std::string& dir) {
  const fs::path a = fs::absolute(path).lexically_normal();
  const fs::path d = fs::absolute(dir).lexically_normal();
  const fs::path r = a.lexically_relative(d);
  return r.empty() ? a.string() : r.generic_string();
}

// A YAML scalar for a path: quoted when it holds anything a plain scalar may not.
std::string YamlPath(const std::string& p) {
  if (p.find_first_of(":#{}[],&*!|>'\"%@`") == std::string::npos && !p.empty() && p.front() != ' ' && p.back() != ' ') {
    return p;
  }
  std::string q = "\"";
  for (char c : p) q += (c == '"' || c == '\\') ? std::string("\\") + c : std::string(1, c);
  return q + "\"";
}

// The tones a confirmation simulates, as narrow bands (their union over the points; a virtual
// test there simulates only the records that play them): per point, `spread` tones evenly over
// its band (the time-domain cost as a whole, sampled) and the `sharp` ones where the candidate's
// fitted linear model and the stage's differ most (where the effect acts).
std::vector<modal::FrequencyBand> ConfirmationTones(const Stage& st, const Scored& c, int sharp, int spread) {
  std::vector<modal::FrequencyBand> bands;
  for (const auto& pt : c.problem->points()) {
    try {
      const models::Assembly as(*st.model.network, st.model.parameters.values(), pt.op);
      const models::Assembly ac(*c.problem->model().network, c.full_params_si, pt.op);
      const auto ts = models::ComputeTtfrf(as, pt.frequency_Hz);
      const auto tc = models::ComputeTtfrf(ac, pt.frequency_Hz);
      std::vector<std::pair<double, double>> d;  // |dB difference|, tone
      for (size_t i = 0; i < pt.frequency_Hz.size(); ++i) {
        d.push_back({std::abs(20 * std::log10(tc.magnitude[i] / ts.magnitude[i])), pt.frequency_Hz[i]});
      }
      const auto add = [&bands](double f) { bands.push_back({f * (1 - 1e-9), f * (1 + 1e-9)}); };
      const size_t n = d.size();
      for (int k = 0; k < spread && n > 0; ++k) {
        add(d[spread == 1 ? 0 : static_cast<size_t>(std::lround(k * (n - 1.0) / (spread - 1)))].second);
      }
      std::sort(d.begin(), d.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
      for (size_t i = 0; i < n && static_cast<int>(i) < sharp; ++i) add(d[i].second);
    } catch (const std::exception&) {
      return {};  // a model that cannot be evaluated there: no selection (all tones)
    }
  }
  return bands;
}

// The data cost (0.5 sum r^2 of the data residuals) of a fitted model in the virtual test of the
// CALIB's plan: the time-domain check of a finding made with the describing function. `bands`
// (if not empty) replace the CALIB's; only the magnitude (and phase) terms count there.
std::optional<double> TimeCost(CalibConfig c, const models::Model& model,
                               const std::vector<std::pair<std::string, double>>& fitted, const data::Dataset& dataset,
                               int threads, const std::vector<modal::FrequencyBand>& bands, std::string* why) {
  if (c.plan_path.empty()) {
    *why = "the CALIB has no plan";
    return std::nullopt;
  }
  c.mode = calibration::EvalMode::Time;
  c.polish.enabled = false;
  c.solver.threads = std::max(1, threads);
  c.solver.jacobian = calibration::JacobianKind::Parallel;
  c.initial_from.clear();
  c.initial_si = fitted;
  if (!bands.empty()) {
    c.bands = bands;
    c.objective.fn = c.objective.zeta = 0;
    c.objective.antiresonance_order = c.objective.antiresonance_depth = 0;
    c.objective.cutoff = c.objective.low_frequency_gain = 0;
    c.objective.mode_band.reset();
    c.objective.antiresonance_band.reset();
    c.objective.lowpass_gain_below_Hz.reset();
  }
  try {
    const calibration::Problem p(c, model, dataset);
    const std::vector<double> u = p.InitialScaled();
    std::vector<double> r(static_cast<size_t>(p.num_residuals()));
    if (!p.Residuals(u.data(), r.data(), /*parallel=*/true)) {
      *why = p.first_failure() ? p.first_failure()->ToString() : "the virtual test failed";
      return std::nullopt;
    }
    double cost = 0;
    for (int i = 0; i < p.num_data_residuals(); ++i) cost += 0.5 * r[static_cast<size_t>(i)] * r[static_cast<size_t>(i)];
    return cost;
  } catch (const std::exception& e) {
    *why = e.what();
    return std::nullopt;
  }
}

// A candidate that lowers the BIC by more than the threshold and the RSS by the minimum gain.
bool PassesRules(const Scored& c, const DiagnoseOptions& options) {
  return c.delta_bic < -options.threshold && c.cost_reduction >= options.min_gain;
}

// The ambiguous runner-up ranks first when it predicts the speeds left out of the fit better by
// this factor (leave-one-speed-out RSS) and passes what the winner passed.
constexpr double kLosoTieBreak = 0.5;

// The tones (one-tone bands) in ascending order, each once.
std::vector<modal::FrequencyBand> DistinctTones(std::vector<modal::FrequencyBand> bands) {
  std::sort(bands.begin(), bands.end(), [](const auto& a, const auto& b) { return a.lo_Hz < b.lo_Hz; });
  bands.erase(std::unique(bands.begin(), bands.end(),
                          [](const auto& a, const auto& b) { return std::abs(a.lo_Hz - b.lo_Hz) <= 1e-9 * b.lo_Hz; }),
              bands.end());
  return bands;
}

// Whether candidate c may be the winner as far as the virtual test goes: true when it need not
// or cannot be confirmed (no --confirm, no plan, the calibrated model's own virtual test fails:
// c.confirmation says which) or when it lowers the time-domain cost by --min-gain at the tones
// where the two linear models differ most (both simulated there); false (c.confirmation says
// why) otherwise.
bool ConfirmInTimeMode(const Stage& st, Scored& c, const data::Dataset& dataset, const DiagnoseOptions& options) {
  if (!options.confirm) return true;
  if (c.problem->config().plan_path.empty()) {
    c.confirmation = "not confirmed in time mode: the CALIB has no plan";
    return true;
  }
  // both models in the virtual test, at the tones where their linear predictions differ most
  const auto bands = DistinctTones(ConfirmationTones(st, c, options.confirm_sharp, options.confirm_spread));
  std::string why_stage, why;
  const auto stage = TimeCost(st.config, st.model, st.fitted_si, dataset, options.jobs, bands, &why_stage);
  if (!stage) {
    c.confirmation = "not confirmed in time mode: the calibrated model's virtual test failed: " + why_stage;
    return true;
  }
  c.stage_time_cost = stage;
  c.time_cost = TimeCost(c.problem->config(), c.problem->model(), c.fitted_si, dataset, options.jobs, bands, &why);
  if (!c.time_cost) {
    c.confirmation = "not confirmed: its virtual test failed: " + why;
    return false;
  }
  const double gain = 1 - *c.time_cost / *stage;
  if (options.progress) {
    options.progress(fmt::format("diagnose: virtual test of {} on {} at {} tones: cost {:.4g} -> {:.4g} ({:+.0f} %)",
                                 c.candidate.effect, c.candidate.target, bands.size(), *stage, *c.time_cost, -100 * gain));
  }
  if (gain >= options.min_gain) {
    c.confirmation = fmt::format(
        "confirmed in the virtual test of the plan at {} tones: time-domain cost {:.4g} -> {:.4g} ({:+.0f} %)", bands.size(),
        *stage, *c.time_cost, -100 * gain);
    return true;
  }
  c.confirmation = fmt::format("not confirmed in the virtual test of the plan: time-domain cost {:.4g} -> {:.4g} "
                               "({:+.0f} %, below the {:.0f} % a finding needs there)",
                               *stage, *c.time_cost, -100 * gain, 100 * options.min_gain);
  return false;
}

// Occam in the virtual test. A flexible effect can fit the linear mode's own error (the
// describing function against time-domain data) as well as the data: in the linear fit it then
// beats a simpler effect by more than the data say. So when the confirmed winner has more free
// parameters than a runner-up that passes the rules and lowers the BIC at least
// DiagnoseOptions::simpler_share as much, both are simulated in the virtual test of the plan at
// the union of their confirmation tones; if the runner-up fits there at least as well, it is
// confirmed in its own right and ranks first (the list is then out of dBIC order between the two,
// as after the leave-one-speed-out tie-break, and the round's ambiguity is this comparison, not
// the usual near runner-up). Returns the sentence that says so ("" when nothing changed). Only
// the best such runner-up is tried: two virtual tests, four with its own confirmation (the
// stage's and its own at its confirmation tones).
std::string PreferTheSimplerInTimeMode(const Stage& st, const data::Dataset& dataset, const DiagnoseOptions& options,
                                       Round& round) {
  const size_t wi = static_cast<size_t>(round.winner);
  const Scored& w = round.candidates[wi];
  if (!w.time_cost || !options.confirm) return "";
  for (size_t i = wi + 1; i < round.candidates.size(); ++i) {
    Scored& r = round.candidates[i];
    if (!r.plausible) break;
    if (!PassesRules(r, options) || r.fitted_si.size() >= w.fitted_si.size()) continue;
    if (r.delta_bic > options.simpler_share * w.delta_bic) break;  // ranked: the rest lower it less still
    if (options.should_stop && options.should_stop()) return "";
    auto bands = ConfirmationTones(st, w, options.confirm_sharp, options.confirm_spread);
    const auto more = ConfirmationTones(st, r, options.confirm_sharp, options.confirm_spread);
    bands.insert(bands.end(), more.begin(), more.end());
    bands = DistinctTones(std::move(bands));
    std::string why;
    const auto cost_w = TimeCost(w.problem->config(), w.problem->model(), w.fitted_si, dataset, options.jobs, bands, &why);
    const auto cost_r = TimeCost(r.problem->config(), r.problem->model(), r.fitted_si, dataset, options.jobs, bands, &why);
    if (options.progress && cost_w && cost_r) {
      options.progress(fmt::format("diagnose: virtual test at {} tones, {} on {} ({} free) against {} on {} ({} free): cost "
                                   "{:.4g} against {:.4g}",
                                   bands.size(), w.candidate.effect, w.candidate.target, w.fitted_si.size(), r.candidate.effect,
                                   r.candidate.target, r.fitted_si.size(), *cost_w, *cost_r));
    }
    if (!cost_w || !cost_r) {
      if (options.progress) options.progress("diagnose: the simpler runner-up not compared in the virtual test: " + why);
      return "";
    }
    if (*cost_r > *cost_w) return "";
    if (!ConfirmInTimeMode(st, r, dataset, options)) return "";
    std::string sentence = fmt::format(
        "{} on {} lowers the BIC of the linear fit more (dBIC {:+.1f} against {:+.1f}) with {} free parameters against {}, "
        "but in the virtual test of the plan at {} tones {} on {} fits as well or better (cost {:.4g} against {:.4g}): the "
        "simpler effect ranks first, the other's extra freedom fits the linear mode's error",
        w.candidate.effect, w.candidate.target, w.delta_bic, r.delta_bic, w.fitted_si.size(), r.fitted_si.size(), bands.size(),
        r.candidate.effect, r.candidate.target, *cost_w, *cost_r);
    std::swap(round.candidates[wi], round.candidates[i]);
    return sentence;
  }
  return "";
}

// The leave-one-speed-out prediction of a candidate against the stage's (computed once per
// round): the figures and a sentence. A score, not a rule: an effect that truly varies from one
// test speed to the next without a law (Table 5.4's CPA damping, 0.001/0.003/0.002/0.003 Nm s/rad)
// is not predicted from its neighbours either, so failing here says "trust it only at the tested
// speeds", not "it is not there".
void ScoreLeaveOneSpeedOut(const Stage& st, Scored& c, const data::Dataset& dataset, const DiagnoseOptions& options, Round& round) {
  const auto t0 = std::chrono::steady_clock::now();
  if (!round.stage_loso) {
    round.stage_loso = ComputeLeaveOneSpeedOut(st.config, st.model, dataset, options.jobs, options.should_stop);
    if (options.progress && round.stage_loso->ok()) {
      options.progress(fmt::format("diagnose: leave one speed out, calibrated model: RSS {:.4g}, rms {:.3f} dB ({} refits)",
                                   round.stage_loso->rss, round.stage_loso->rms_db, round.stage_loso->refits));
    }
  }
  const LeaveOneSpeedOut& base = *round.stage_loso;
  if (!base.ok()) {
    c.loso_verdict = "not scored leaving one speed out: " + base.failure;
  } else {
    models::Model fitted = c.problem->model();
    for (size_t i = 0; i < c.full_params_si.size(); ++i) fitted.parameters.SetByIndex(static_cast<int>(i), c.full_params_si[i]);
    c.loso = ComputeLeaveOneSpeedOut(c.problem->config(), fitted, dataset, options.jobs, options.should_stop);
    if (!c.loso->ok()) {
      c.loso_verdict = "not scored leaving one speed out: " + c.loso->failure;
    } else {
      const bool better = c.loso->rss < base.rss;
      c.loso_verdict = fmt::format("leaving each test speed out in turn, it predicts {} (RSS {:.4g} against the calibrated model's "
                                   "{:.4g}, rms {:.3f} against {:.3f} dB){}",
                                   better ? "them better" : "them worse", c.loso->rss, base.rss, c.loso->rms_db, base.rms_db,
                                   better ? "" : ": it follows each tested speed, but its neighbours do not tell its value "
                                                 "between them; trust it at the tested speeds only");
      if (options.progress) {
        options.progress(fmt::format("diagnose: leave one speed out, {} on {}: RSS {:.4g} ({:+.0f} %)", c.candidate.effect,
                                     c.candidate.target, c.loso->rss, 100 * (c.loso->rss / base.rss - 1)));
      }
    }
  }
  round.loso_seconds += Seconds(t0);
}

// Polls DiagnoseOptions::should_stop for the stage fits.
class StopObserver final : public calibration::FitObserver {
 public:
  explicit StopObserver(const DiagnoseOptions& o) : o_(o) {}
  bool ShouldStop() override { return o_.should_stop && o_.should_stop(); }

 private:
  const DiagnoseOptions& o_;
};

}  // namespace

std::string EffectValue::Text() const {
  const double v = unit.empty() ? value_si : models::FromSi(value_si, unit, quantity);
  std::string out = fmt::format("{:.4g}", v);
  if (std::isfinite(std_error_si)) {
    out += fmt::format(" ± {:.2g}", unit.empty() ? std_error_si : models::FromSi(std_error_si, unit, quantity));
  }
  if (!unit.empty()) out += " " + unit;
  if (baseline_si != 0 && !knot_rpm) {
    const double added = unit.empty() ? value_si - baseline_si : models::FromSi(value_si - baseline_si, unit, quantity);
    out += fmt::format(" ({:+.4g} {} added)", added, unit);
  }
  if (knot_rpm) out = fmt::format("{} at {:.0f} rpm", out, *knot_rpm);
  if (on_bound) out += " [on a bound]";
  return out;
}

Stage FitStage(const std::string& calib_text, const std::string& calib_source, const std::string& model_text,
               const std::string& model_source, const data::Dataset& dataset, const DiagnoseOptions& options) {
  Stage st;
  st.calib_text = calib_text;
  st.calib_source = calib_source;
  st.config = calibration::ParseCalibConfig(calib_text, calib_source, fs::path(calib_source).parent_path().string());
  ForDiagnosis(st.config, options.jobs);
  st.config.model_text = model_text;
  st.model_source = model_source;
  StopObserver stop(options);
  calibration::FitOutcome out =
      calibration::Fit(st.config, models::LoadModelFromString(model_text, model_source), dataset, {}, &stop);
  if (FitFailed(out.summary)) {
    throw std::runtime_error(fmt::format("{}: the fit to diagnose failed: {}", calib_source, out.summary.BriefReport()));
  }
  const auto& p = *out.problem;
  const auto& r = out.result;
  st.figures = FiguresOf(r, p);
  for (size_t j = 0; j < p.parameters().size(); ++j) {
    const auto& fp = p.parameters()[j];
    st.fitted_si.emplace_back(fp.name, r.value_si[j]);
    st.parameters.push_back(fp);
  }
  st.std_error_si = r.std_error_si;
  for (const auto& pt : p.points()) {
    st.point_ids.push_back(pt.id);
    st.speeds_rpm.push_back(pt.speed_rpm);
  }
  st.multi_tone = PlaysSeveralTonesPerRecord(st.config, dataset);
  st.suspicious = Suspicious(st);
  st.model_text = models::WriteParameterValues(model_text, model_source, r.full_params_si);
  st.model = models::LoadModelFromString(st.model_text, model_source);
  return st;
}

Stage LoadStage(const std::string& calib_path, const data::Dataset& dataset, const DiagnoseOptions& options) {
  const std::string calib_text = ReadText(calib_path, "calibration setup");
  const CalibConfig cfg =
      calibration::ParseCalibConfig(calib_text, calib_path, fs::path(calib_path).parent_path().string());
  calibration::RequireSingleBuild(cfg, "ttfit diagnose");
  const std::optional<std::string> model_text = calibration::ModelFileText(cfg);
  if (!model_text) throw std::invalid_argument(fmt::format("{}: cannot read the model file", cfg.model_path));
  // a variant is patched as the whole model it stands for (effects add elements to `elements:`)
  return FitStage(calib_text, calib_path, models::FlattenModelText(*model_text, cfg.model_path), cfg.model_path, dataset,
                  options);
}

bool PlaysSeveralTonesPerRecord(const calibration::CalibConfig& config, const data::Dataset& dataset) {
  if (!config.plan_path.empty()) {
    try {
      const signal::TestPlan plan = signal::LoadTestPlan(config.plan_path);
      for (size_t p = 0; p < plan.points.size(); ++p) {
        for (const auto& rec : estimation::PlanToneRecords(plan, p)) {
          if (rec.frequency_Hz.size() > 1) return true;
        }
      }
      return false;
    } catch (const std::exception&) {
      // a plan the fit did not need to read (no amplitude-dependent element): the dataset says
    }
  }
  for (const auto& pt : dataset.points) {
    std::set<int> seen;
    for (const int r : pt.record) {
      if (!seen.insert(r).second) return true;
    }
  }
  return false;
}

std::vector<Candidate> EnumerateCandidates(const Stage& st, const DiagnoseOptions& options,
                                           std::vector<std::string>* skipped) {
  std::set<double> speeds(st.speeds_rpm.begin(), st.speeds_rpm.end());
  const EffectContext ctx{st.model, st.model_text, st.config, std::vector<double>(speeds.begin(), speeds.end()),
                          skipped};
  std::vector<Candidate> all;
  for (const auto& e : EffectCatalog()) {
    if (!options.effects.empty() &&
        std::find(options.effects.begin(), options.effects.end(), e->name()) == options.effects.end()) {
      continue;
    }
    try {
      for (auto& c : e->Enumerate(ctx)) all.push_back(std::move(c));
    } catch (const std::exception& ex) {
      // a place the model file's text cannot be patched at (an alias, a tag, a shared line)
      if (skipped) skipped->push_back(fmt::format("{}: not enumerated: {}", e->name(), ex.what()));
    }
  }
  return all;
}

Round DiagnoseStage(const Stage& st, const data::Dataset& dataset, const DiagnoseOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  Round round;
  const std::vector<Candidate> candidates = EnumerateCandidates(st, options, &round.skipped);
  std::vector<Scored> scored(candidates.size());
  std::atomic<int> done{0};
  std::mutex progress_mutex;
  ParallelFor(candidates.size(), options.jobs, [&](size_t i) -> bool {
    if (options.should_stop && options.should_stop()) return false;
    scored[i] = Evaluate(st, candidates[i], dataset, options);
    const int d = ++done;
    if (options.progress) {
      const auto& s = scored[i];
      std::lock_guard<std::mutex> lock(progress_mutex);
      options.progress(fmt::format("diagnose: {}/{} candidates  {} on {}: {}  {:.1f} s", d, candidates.size(),
                                   s.candidate.effect, s.candidate.target,
                                   s.evaluated ? fmt::format("dBIC {:+.1f}", s.delta_bic) : "failed", Seconds(t0)));
    }
    return true;
  });
  for (auto& s : scored) {
    if (s.candidate.effect.empty()) continue;  // not run (stopped)
    round.evaluated += s.evaluated ? 1 : 0;
    round.candidates.push_back(std::move(s));
  }
  std::stable_sort(round.candidates.begin(), round.candidates.end(), [](const Scored& a, const Scored& b) {
    const int ra = a.evaluated ? (a.plausible ? 0 : 1) : 2, rb = b.evaluated ? (b.plausible ? 0 : 1) : 2;
    if (ra != rb) return ra < rb;
    return a.evaluated && b.evaluated && a.delta_bic < b.delta_bic;
  });
  for (auto& s : round.candidates) {
    if (!s.evaluated) continue;
    s.sentence = fmt::format("{} on {} ({}) lowers the data misfit (RSS) by {:.0f} % (rms {:.3f} -> {:.3f} dB, dBIC {:+.1f})",
                             s.candidate.effect, s.candidate.target, ValuesText(s), 100 * s.cost_reduction,
                             st.figures.rms_db, s.figures.rms_db, s.delta_bic);
    const std::string lands = WhereItLands(st.figures, s.figures);
    if (!lands.empty()) s.sentence += ": " + lands;
    if (!s.plausible) s.sentence += "; not plausible: " + s.implausible;
  }
  if (options.should_stop && options.should_stop()) {
    round.verdict = "interrupted";
    round.seconds = Seconds(t0);
    return round;
  }
  // the winner: the first plausible candidate that passes both rules and, with a plan, is
  // confirmed in the virtual test (at most three are tried there)
  const auto tc = std::chrono::steady_clock::now();
  int tried = 0;
  for (size_t i = 0; i < round.candidates.size(); ++i) {
    auto& c = round.candidates[i];
    if (!c.plausible) break;
    if (!PassesRules(c, options)) continue;
    const bool needs_test = options.confirm && !c.problem->config().plan_path.empty();
    if (needs_test && tried++ >= 3) break;
    if (ConfirmInTimeMode(st, c, dataset, options)) {
      round.winner = static_cast<int>(i);
      break;
    }
  }
  const std::string occam = round.winner >= 0 ? PreferTheSimplerInTimeMode(st, dataset, options, round) : "";
  if (round.winner >= 0 && options.leave_one_speed_out && !(options.should_stop && options.should_stop())) {
    ScoreLeaveOneSpeedOut(st, round.candidates[static_cast<size_t>(round.winner)], dataset, options, round);
  }
  if (round.winner >= 0) {
    // a runner-up that explains the residual about as well
    const size_t wi = static_cast<size_t>(round.winner);
    if (!occam.empty()) round.ambiguity = occam;
    for (size_t i = wi + 1; occam.empty() && i < round.candidates.size(); ++i) {
      const auto& r = round.candidates[i];
      if (!r.plausible) break;
      const auto& w = round.candidates[wi];
      const double gap = r.delta_bic - w.delta_bic;
      if (gap >= std::max(6.0, 0.1 * std::abs(w.delta_bic))) break;
      std::string ambiguity = fmt::format("{} on {} explains the residual about as well (dBIC {:+.1f} against {:+.1f}); {}",
                                          r.candidate.effect, r.candidate.target, r.delta_bic, w.delta_bic,
                                          SeparatingTest(w, r));
      auto& runner = round.candidates[i];
      if (options.leave_one_speed_out && w.loso && w.loso->ok() && !(options.should_stop && options.should_stop())) {
        ScoreLeaveOneSpeedOut(st, runner, dataset, options, round);
        if (runner.loso && runner.loso->ok()) {
          const bool runner_better = runner.loso->rss < w.loso->rss;
          ambiguity += fmt::format("; leaving each test speed out, {} predicts them better (RSS {:.4g} against {:.4g})",
                                   runner_better ? runner.candidate.effect : w.candidate.effect,
                                   std::min(runner.loso->rss, w.loso->rss), std::max(runner.loso->rss, w.loso->rss));
          // Equally good in sample, clearly better out of sample: the runner-up ranks first (a
          // table that fits each speed's noise against a law over speed), if it passes the rules
          // and its confirmation as the winner did.
          if (runner.loso->rss < kLosoTieBreak * w.loso->rss && PassesRules(runner, options) &&
              ConfirmInTimeMode(st, runner, dataset, options)) {
            ambiguity = fmt::format("{} on {} explains the tested speeds about as well (dBIC {:+.1f} against {:+.1f}) but "
                                    "predicts the speeds left out of its fit worse (RSS {:.4g} against {:.4g}), so it ranks "
                                    "second; {}",
                                    w.candidate.effect, w.candidate.target, w.delta_bic, runner.delta_bic, w.loso->rss,
                                    runner.loso->rss, SeparatingTest(runner, w));
            std::swap(round.candidates[wi], round.candidates[i]);
          }
        }
      }
      round.ambiguity = std::move(ambiguity);
      break;
    }
    const auto& w = round.candidates[wi];
    round.verdict = w.sentence + (w.loso_verdict.empty() ? "" : "; " + w.loso_verdict) +
                    (w.confirmation.empty() ? "" : "; " + w.confirmation);
  } else {
    std::string unconfirmed;
    for (const auto& c : round.candidates) {
      if (c.confirmation.rfind("not confirmed", 0) == 0) {
        unconfirmed += fmt::format("; {} on {} {}", c.candidate.effect, c.candidate.target, c.confirmation);
      }
    }
    // the best implausible candidate that would pass the rules: where to look by hand
    std::string closest;
    for (const auto& c : round.candidates) {
      if (c.evaluated && !c.plausible && c.delta_bic < -options.threshold && c.cost_reduction >= options.min_gain) {
        closest = fmt::format("; closest: {} on {} (dBIC {:+.1f}, RSS -{:.0f} %), not plausible: {}", c.candidate.effect,
                              c.candidate.target, c.delta_bic, 100 * c.cost_reduction, c.implausible);
        break;
      }
    }
    round.verdict = fmt::format(
        "no missing effect found: no plausible candidate lowers the BIC by more than {:g} and the RSS by {:.0f} % or "
        "more{} ({} candidates fitted){}{}",
        options.threshold, 100 * options.min_gain, options.confirm ? ", confirmed in the virtual test" : "",
        round.evaluated, unconfirmed, closest);
  }
  round.confirm_seconds = Seconds(tc);  // the leave-one-speed-out refits included (the summary tells them apart)
  round.seconds = Seconds(t0);
  return round;
}

Stage ApplyCandidate(const Stage& st, const Scored& c, const data::Dataset& dataset, const std::string& dir, int round,
                     const DiagnoseOptions& options, bool hold_absorbed) {
  if (!c.evaluated) throw std::invalid_argument(fmt::format("candidate {} on {} was not fitted", c.candidate.effect, c.candidate.target));
  // the CALIB parameter held at its start value (the held variant): its item in `parameters:`
  std::optional<size_t> held_item;
  if (hold_absorbed) {
    if (c.absorbed.empty() || c.held_full_params_si.empty()) {
      throw std::invalid_argument(fmt::format("{} on {} has no held variant: no note says a CALIB parameter may have "
                                              "absorbed it (correlated beyond |r| = {:g}, and as good held at its start "
                                              "value with the effect resolved)",
                                              c.candidate.effect, c.candidate.target, options.absorbed_r));
    }
    for (size_t i = 0; i < st.config.parameters.size(); ++i) {
      if (st.config.parameters[i].path == c.correlated_with) held_item = i;
    }
    if (!held_item) {
      throw std::invalid_argument(fmt::format("{} on {}: {} is not an entry of the CALIB's parameters:", c.candidate.effect,
                                              c.candidate.target, c.correlated_with));
    }
  }
  const std::vector<double>& values = hold_absorbed ? c.held_full_params_si : c.full_params_si;
  const std::string held_note =
      hold_absorbed ? fmt::format("; {} held at its start value (it may have absorbed the effect)", c.correlated_with) : "";
  const std::string model_name = fmt::format("model_r{}.yaml", round);
  const std::string calib_name = fmt::format("calibrate_r{}.yaml", round);
  const std::string model_source = (fs::path(dir) / model_name).string();
  const std::string calib_source = (fs::path(dir) / calib_name).string();
  const std::string header = fmt::format("# Written by ttfit diagnose (round {}) from {}: {}{}; values fitted (linear mode)",
                                         round, st.model_source, c.candidate.change, held_note);
  const std::string model_text = models::WriteParameterValues(c.candidate.model_text, model_source, values, header);
  // the CALIB: the original text, pointing at the new model, with the effect's parameters
  std::string t = st.calib_text;
  const std::string& src = st.calib_source;
  t = yaml_patch::ReplaceValue(t, src, {"model"}, YamlPath(model_name));
  t = yaml_patch::ReplaceValue(t, src, {"dataset"}, YamlPath(RelativeTo(st.config.dataset_path, dir)));
  if (yaml_patch::Has(t, {"plan"}) && !st.config.plan_path.empty()) {
    t = yaml_patch::ReplaceValue(t, src, {"plan"}, YamlPath(RelativeTo(st.config.plan_path, dir)));
  }
  if (yaml_patch::Has(t, {"initial_from"})) t = yaml_patch::RemoveMapEntry(t, src, {}, "initial_from");
  const std::string note = fmt::format("added by ttfit diagnose round {}: {} on {}", round, c.candidate.effect,
                                       c.candidate.target);
  {
    // the items leaving `parameters:`, the later first (the earlier keep their index)
    std::vector<size_t> removed;
    if (c.candidate.replaces_parameter) removed.push_back(static_cast<size_t>(*c.candidate.replaces_parameter));
    if (held_item && std::find(removed.begin(), removed.end(), *held_item) == removed.end()) removed.push_back(*held_item);
    std::sort(removed.rbegin(), removed.rend());
    for (const size_t i : removed) t = yaml_patch::RemoveSequenceItem(t, src, {"parameters"}, i);
  }
  for (const auto& p : c.candidate.parameters) {
    if (p.table && c.candidate.replaces_table) {
      const std::vector<std::string> item = {"tables", std::to_string(*c.candidate.replaces_table)};
      auto with_key = item;
      with_key.push_back("fixed_knots");
      if (yaml_patch::Has(t, with_key)) {
        try {
          t = yaml_patch::RemoveMapEntry(t, src, item, "fixed_knots");
        } catch (const std::runtime_error&) {
          t = yaml_patch::ReplaceValue(t, src, with_key, "[]");  // "- fixed_knots: [...]": the key opens the item
        }
      }
      for (const auto& [key, value] : {std::pair<std::string, std::string>{"lower", p.lower}, {"upper", p.upper}}) {
        auto k = item;
        k.push_back(key);
        t = yaml_patch::Has(t, k) ? yaml_patch::ReplaceValue(t, src, k, value)
                                  : yaml_patch::InsertMapEntry(t, src, item, key, value);
      }
      continue;
    }
    // a knot's path ("tc.capacity_factor[3]") holds flow indicators: quoted in the flow map
    const bool quote = p.path.find_first_of("[]{},#") != std::string::npos;
    std::string item = fmt::format("{{path: {}, lower: {}, upper: {}", quote ? "\"" + p.path + "\"" : p.path, p.lower, p.upper);
    if (p.scale == calibration::Scale::Log) item += ", scale: log";
    if (p.monotone) item += ", monotone: true";
    item += "}";
    t = yaml_patch::AppendSequenceItem(t, src, {p.table ? "tables" : "parameters"}, item, note);
  }
  {
    const bool bom = t.rfind("\xEF\xBB\xBF", 0) == 0;
    const std::string eol = t.find("\r\n") != std::string::npos ? "\r\n" : "\n";
    const std::string header =
        fmt::format("# Written by ttfit diagnose (round {}) from {}: {}{}", round, st.calib_source, c.candidate.change,
                    held_note) + eol;
    t.insert(bom ? 3 : 0, header);
  }
  Stage next = FitStage(t, calib_source, model_text, model_source, dataset, options);
  // the start values stay the first CALIB's (the applied model holds fitted values), but for a
  // CALIB parameter the effect replaced with one of its own at the same path (a spring's free
  // part): that one starts where the effect started it
  const std::string replaced =
      c.candidate.replaces_parameter ? st.config.parameters[static_cast<size_t>(*c.candidate.replaces_parameter)].path : "";
  const bool readded = !replaced.empty() && std::any_of(c.candidate.parameters.begin(), c.candidate.parameters.end(),
                                                        [&](const EffectParameter& p) { return !p.table && p.path == replaced; });
  for (size_t i = 0; i < next.fitted_si.size(); ++i) {
    if (readded && next.fitted_si[i].first == replaced) {
      next.parameters[i].initial_si =
          models::LoadModelFromString(c.candidate.model_text, st.model_source).parameters.Get(replaced);
      continue;
    }
    for (size_t j = 0; j < st.fitted_si.size(); ++j) {
      if (st.fitted_si[j].first == next.fitted_si[i].first) next.parameters[i].initial_si = st.parameters[j].initial_si;
    }
  }
  next.suspicious = Suspicious(next);
  next.effect = fmt::format("{} on {}: {}{}", c.candidate.effect, c.candidate.target, c.candidate.change, held_note);
  return next;
}

static nlohmann::json LosoJson(const LeaveOneSpeedOut& l) {
  using nlohmann::json;
  if (!l.ok()) return json{{"failure", l.failure}};
  json speeds = json::array();
  for (const auto& s : l.speeds) {
    speeds.push_back({{"speed_rpm", s.speed_rpm}, {"points", s.points}, {"held", s.held}, {"rss", s.rss}, {"rms_db", s.rms_db}});
  }
  return json{{"rss", l.rss}, {"rms_db", l.rms_db}, {"refits", l.refits}, {"speeds", speeds}};
}

std::string DiagnosisJson(const std::vector<Stage>& stages, const std::vector<Round>& rounds) {
  using nlohmann::json;
  json j;
  j["format"] = "ttfit-diagnosis";
  json js = json::array();
  for (const auto& st : stages) {
    json s = {{"calib", st.calib_source}, {"model", st.model_source}, {"effect", st.effect}};
    s["fit"] = FiguresJson(st.figures, st.point_ids);
    s["suspicious"] = st.suspicious;
    json params = json::array();
    for (size_t i = 0; i < st.fitted_si.size(); ++i) {
      const auto& fp = st.parameters[i];
      const auto conv = [&](double v) { return fp.user_unit.empty() ? v : models::FromSi(v, fp.user_unit, fp.quantity); };
      params.push_back({{"path", st.fitted_si[i].first},
                        {"value", conv(st.fitted_si[i].second)},
                        {"std_error", std::isfinite(st.std_error_si[i]) ? json(conv(st.std_error_si[i])) : json(nullptr)},
                        {"initial", conv(fp.initial_si)},
                        {"unit", fp.user_unit},
                        {"value_si", st.fitted_si[i].second}});
    }
    s["parameters"] = params;
    js.push_back(s);
  }
  j["stages"] = js;
  json jr = json::array();
  for (size_t ri = 0; ri < rounds.size(); ++ri) {
    const auto& r = rounds[ri];
    json round = {{"round", ri + 1},
                  {"verdict", r.verdict},
                  {"winner", r.winner >= 0 ? json(r.winner + 1) : json(nullptr)},
                  {"ambiguity", r.ambiguity ? json(*r.ambiguity) : json(nullptr)},
                  {"evaluated", r.evaluated},
                  {"skipped", r.skipped},
                  {"seconds", r.seconds},
                  {"confirm_seconds", r.confirm_seconds},
                  {"leave_one_speed_out_seconds", r.loso_seconds},
                  {"stage_leave_one_speed_out", r.stage_loso ? LosoJson(*r.stage_loso) : json(nullptr)}};
    json cs = json::array();
    for (size_t i = 0; i < r.candidates.size(); ++i) {
      const auto& c = r.candidates[i];
      json cj = {{"rank", i + 1},
                 {"effect", c.candidate.effect},
                 {"target", c.candidate.target},
                 {"change", c.candidate.change},
                 {"physics", c.candidate.physics},
                 {"signature", c.candidate.signature},
                 {"evaluated", c.evaluated},
                 {"plausible", c.plausible},
                 {"seconds", c.seconds}};
      if (!c.evaluated) {
        cj["failure"] = c.failure;
      } else {
        cj["delta_bic"] = c.delta_bic;
        cj["cost_reduction"] = c.cost_reduction;
        cj["implausible"] = c.implausible.empty() ? json(nullptr) : json(c.implausible);
        cj["sentence"] = c.sentence;
        cj["fit"] = FiguresJson(c.figures, ri < stages.size() ? stages[ri].point_ids : std::vector<std::string>{});
        json vals = json::array();
        for (const auto& v : c.values) {
          vals.push_back({{"path", v.path},
                          {"value", v.unit.empty() ? v.value_si : models::FromSi(v.value_si, v.unit, v.quantity)},
                          {"std_error", std::isfinite(v.std_error_si)
                                            ? json(v.unit.empty() ? v.std_error_si
                                                                  : models::FromSi(v.std_error_si, v.unit, v.quantity))
                                            : json(nullptr)},
                          {"unit", v.unit},
                          {"value_si", v.value_si},
                          {"baseline_si", v.baseline_si},
                          {"knot_rpm", v.knot_rpm ? json(*v.knot_rpm) : json(nullptr)},
                          {"on_bound", v.on_bound},
                          {"text", v.Text()}});
        }
        cj["values"] = vals;
        cj["correlated_with"] = c.correlated_with.empty() ? json(nullptr) : json(c.correlated_with);
        cj["correlation"] = c.correlated_with.empty() ? json(nullptr) : json(c.correlation);
        cj["held_rss"] = c.held_rss ? json(*c.held_rss) : json(nullptr);
        json held = json::array();
        for (const auto& v : c.held_values) held.push_back({{"path", v.path}, {"text", v.Text()}, {"value_si", v.value_si}});
        cj["held_values"] = held;
        cj["absorbed"] = c.absorbed.empty() ? json(nullptr) : json(c.absorbed);
        cj["time_cost"] = c.time_cost ? json(*c.time_cost) : json(nullptr);
        cj["stage_time_cost"] = c.stage_time_cost ? json(*c.stage_time_cost) : json(nullptr);
        cj["confirmation"] = c.confirmation.empty() ? json(nullptr) : json(c.confirmation);
        cj["leave_one_speed_out"] = c.loso ? LosoJson(*c.loso) : json(nullptr);
        cj["leave_one_speed_out_verdict"] = c.loso_verdict.empty() ? json(nullptr) : json(c.loso_verdict);
      }
      cs.push_back(cj);
    }
    round["candidates"] = cs;
    jr.push_back(round);
  }
  j["rounds"] = jr;
  return j.dump(2) + "\n";
}

std::string HistoryJson(const std::vector<Stage>& stages) {
  using nlohmann::json;
  json revs = json::array();
  for (size_t i = 0; i < stages.size(); ++i) {
    const auto& st = stages[i];
    json r = FiguresJson(st.figures, st.point_ids);
    r["revision"] = i;
    r["calib"] = st.calib_source;
    r["model"] = st.model_source;
    r["effect"] = st.effect.empty() ? json(nullptr) : json(st.effect);
    revs.push_back(r);
  }
  return json{{"format", "ttfit-history"}, {"revisions", revs}}.dump(2) + "\n";
}

std::string FormatStage(const Stage& st) {
  std::string out = fmt::format("{}: {} points, {} free parameters: cost {:.4g}, rms {:.3f} dB, BIC {:.1f}\n",
                                st.calib_source, st.point_ids.size(), st.fitted_si.size(), st.figures.cost,
                                st.figures.rms_db, st.figures.bic);
  for (size_t i = 0; i < st.figures.modal.size(); ++i) {
    const auto& m = st.figures.modal[i];
    const auto pct = [](const std::optional<double>& v) { return v ? fmt::format("{:+.1f} %", *v) : std::string("-"); };
    out += fmt::format("  {:>6.0f} rpm  rms {:.3f} dB  fn {:>8}  zeta {:>8}\n", m.speed_rpm,
                       i < st.figures.rms_db_per_point.size() ? st.figures.rms_db_per_point[i] : 0.0,
                       pct(m.fn_error_pct), pct(m.zeta_error_pct));
  }
  std::string fitted;
  for (size_t i = 0; i < st.fitted_si.size(); ++i) {
    fitted += fmt::format("{}{} = {} {}", fitted.empty() ? "" : ", ", st.fitted_si[i].first,
                          FormatValue(st.fitted_si[i].second, st.parameters[i].user_unit, st.parameters[i].quantity),
                          st.parameters[i].user_unit);
    while (!fitted.empty() && fitted.back() == ' ') fitted.pop_back();
  }
  out += "  fitted: " + fitted + "\n";
  for (const auto& s : st.suspicious) out += "  suspicious: " + s + "\n";
  return out;
}

std::string FormatRound(const Stage& st, const Round& r, int round_number, int show) {
  std::string out = fmt::format("round {}: {} candidates fitted in {:.1f} s{}\n", round_number, r.evaluated,
                                r.seconds - r.confirm_seconds,
                                r.confirm_seconds - r.loso_seconds > 0.05
                                    ? fmt::format(", virtual tests {:.1f} s", r.confirm_seconds - r.loso_seconds)
                                    : "");
  for (int i = 0; i < static_cast<int>(r.candidates.size()) && i < show; ++i) {
    const auto& c = r.candidates[static_cast<size_t>(i)];
    if (!c.evaluated) {
      out += fmt::format("  {:>2}. {:<17} {:<24} not fitted: {}\n", i + 1, c.candidate.effect, c.candidate.target,
                         c.failure);
      continue;
    }
    out += fmt::format("  {:>2}. {:<17} {:<24} dBIC {:>9.1f}  RSS {:>+5.0f} %  rms {:.3f} dB{}\n", i + 1,
                       c.candidate.effect, c.candidate.target, c.delta_bic, -100 * c.cost_reduction, c.figures.rms_db,
                       c.plausible ? "" : "  (" + c.implausible + ")");
    if (i < 3) out += "      " + ValuesText(c) + "\n";
  }
  if (static_cast<int>(r.candidates.size()) > show) {
    out += fmt::format("  ... {} more in diagnosis.json\n", r.candidates.size() - static_cast<size_t>(show));
  }
  out += (r.winner >= 0 ? "  finding: " : "  ") + r.verdict + "\n";
  if (r.ambiguity) out += "  ambiguous: " + *r.ambiguity + "\n";
  for (const auto& c : r.candidates) {
    if (!c.absorbed.empty()) {
      // the command only where the stage is the user's CALIB: a CALIB written by --apply (its
      // first line says so) starts from the fitted values, so holding "at its start value" there
      // would keep the fitted one
      const bool written_by_apply = st.calib_text.find("# Written by ttfit diagnose") < 4;  // after a BOM
      out += "  note: " + c.absorbed +
             (round_number == 1 && st.effect.empty() && !written_by_apply
                  ? fmt::format("; `ttfit diagnose {} --apply {} --hold-absorbed` applies it with {} held",
                                ShellQuote(st.calib_source), ShellQuote(c.candidate.effect + ":" + c.candidate.target),
                                c.correlated_with)
                  : "") +
             "\n";
    }
  }
  if (r.loso_seconds > 0.05) out += fmt::format("  leave one speed out: {:.1f} s\n", r.loso_seconds);
  for (const auto& sk : r.skipped) out += "  skipped: " + sk + "\n";
  return out;
}

}  // namespace ttfit::diagnosis
