// Fit outputs: fit.json, fit.mat, parameters.csv, modal_errors.csv, the fitted model YAML, summary.
#include "estimation/calibration/calibration.hpp"
#include "estimation/calibration/internal/jacobian.hpp"
#include "estimation/data/mat_file.hpp"
#include "models/model_loader.hpp"
#include "models/model_writer.hpp"
#include "models/units.hpp"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace ttfit::calibration {
namespace {

double User(double si, const FreeParameter& fp) {
  return fp.user_unit.empty() ? si : models::FromSi(si, fp.user_unit, fp.quantity);
}

nlohmann::json Opt(const std::optional<double>& v) { return v && std::isfinite(*v) ? nlohmann::json(*v) : nlohmann::json(); }
nlohmann::json Num(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); }

std::string Csv(const std::optional<double>& v, const char* f = "{:.6g}") {
  return v && std::isfinite(*v) ? fmt::format(fmt::runtime(f), *v) : std::string();
}

void WriteAtomic(const std::filesystem::path& path, const std::string& text) {
  const std::filesystem::path tmp = path.string() + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw std::runtime_error(fmt::format("{}: cannot open for writing", path.string()));
    out << text;
    out.close();
    if (!out) {
      std::filesystem::remove(tmp);
      throw std::runtime_error(fmt::format("{}: write failed", path.string()));
    }
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::filesystem::remove(tmp);
    throw std::runtime_error(fmt::format("{}: cannot rename the temporary file: {}", path.string(), ec.message()));
  }
}

// Where a time-mode fit's evaluations spent their time (thread seconds, summed over threads).
std::string TimeBreakdown(const FitResult& r) {
  const EvaluationTimes& t = r.times;
  const double other = std::max(0.0, t.mode_s - t.setup_s - t.search_s - t.orbit_s - t.settle_run_s - t.processing_s);
  std::string s = fmt::format(
      "time in evaluations (thread seconds): virtual tests {:.3g} s (set-up {:.3g}; periodic searches {:.3g}: {} "
      "periods, {} records started at their periodic state; records from their orbits {:.3g}; settle path {:.3g}: {} "
      "records; processing {:.3g}; the rest {:.3g})",
      t.mode_s, t.setup_s, t.search_s, t.periods, t.periodic_records, t.orbit_s, t.settle_run_s, t.settled_records,
      t.processing_s, other);
  if (r.linear_evaluations > 0) s += fmt::format("; linear model (Jacobian, surrogate steps) {:.3g} s", t.linear_s);
  return s + "\n";
}

}  // namespace

std::optional<std::string> ModelFileText(const CalibConfig& config) {
  if (config.model_text) return config.model_text;
  std::ifstream in(config.model_path, std::ios::binary);
  if (!in) return std::nullopt;
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

namespace {

std::string FittedYamlOf(const CalibConfig& config, const models::Model& model, const std::vector<double>& full_si,
                         const std::string& written_to) {
  // The fitted values are spliced into the model file's own text at the places the loader
  // recorded (models::WriteParameterValues): comments and layout stay, nothing is guessed from
  // the YAML tree, and the result is reloaded and checked value by value.
  const std::string& path = config.model_path;
  const std::optional<std::string> file_text = ModelFileText(config);
  if (!file_text) throw std::runtime_error(fmt::format("{}: cannot read the model file to write the fitted model", path));
  const std::string& text = *file_text;
  const auto& ps = model.parameters;
  const std::vector<double>& values = full_si.empty() ? ps.values() : full_si;
  // The file must still describe the problem's model (same parameters in the same order).
  const models::Model file_model = models::LoadModelFromString(text, path);
  bool same = file_model.parameters.size() == ps.size() && values.size() == static_cast<size_t>(ps.size());
  for (int i = 0; same && i < ps.size(); ++i) same = file_model.parameters.info(i).path == ps.info(i).path;
  if (!same) {
    throw std::runtime_error(fmt::format("{}: the model file no longer matches the fitted model (its parameters differ); "
                                         "the fitted model cannot be written",
                                         path));
  }
  const std::string header = fmt::format("# Fitted by ttfit fit from {} (calibration {})", path, config.source);
  return models::WriteParameterValues(text, path, values, header, written_to);
}

}  // namespace

std::string FittedModelYaml(const Problem& problem, const std::vector<double>& full_si, const std::string& written_to) {
  return FittedYamlOf(problem.config(), problem.model(), full_si, written_to);
}

std::string FittedBuildModelYaml(const Problem& problem, int b, const std::vector<double>& full_si, const std::string& written_to) {
  return FittedYamlOf(problem.build_config(b), problem.build_model(b), full_si.empty() ? full_si : problem.BuildParams(full_si, b),
                      written_to);
}

std::vector<std::string> ParameterFlags(double value, double std_error, double lower, double upper) {
  std::vector<std::string> flags;
  const double range = std::isfinite(upper - lower) ? std::abs(upper - lower) : 0;  // an open bound: the value's scale
  const double tol = 1e-6 * std::max({range, std::abs(value), 1e-300});
  if (std::abs(value - lower) <= tol || std::abs(value - upper) <= tol) flags.emplace_back("at bound");
  if (!std::isfinite(std_error) || std_error > 0.5 * std::abs(value)) flags.emplace_back("poorly identified");
  return flags;
}

std::string FitJson(const Problem& problem, const FitResult& r, const std::pair<const Problem*, const FitResult*>& linear_stage) {
  using nlohmann::json;
  json j;
  json params = json::object();
  const auto& ps = problem.parameters();
  for (size_t i = 0; i < ps.size(); ++i) {
    const auto& fp = ps[i];
    params[fp.name] = {
        {"value", User(r.value_si[i], fp)},
        {"unit", fp.user_unit.empty() ? models::SiUnit(fp.quantity) : fp.user_unit},
        {"std_error", Num(User(r.std_error_si[i], fp))},
        {"lower", User(fp.lower_si, fp)},
        {"upper", User(fp.upper_si, fp)},
        {"initial", User(fp.initial_si, fp)},
        {"scale", fp.scale == Scale::Log ? "log" : "linear"},
        {"si", {{"value", r.value_si[i]}, {"unit", models::SiUnit(fp.quantity)}, {"std_error", Num(r.std_error_si[i])},
                {"lower", fp.lower_si}, {"upper", fp.upper_si}}},
    };
    if (fp.table_x) params[fp.name]["knot_rpm"] = *fp.table_x / models::kRpmToRadPerS;  // a speed table's knot
    params[fp.name]["flags"] = ParameterFlags(r.value_si[i], r.std_error_si[i], fp.lower_si, fp.upper_si);
  }
  j["parameters"] = params;
  json modal = json::array();
  for (const auto& m : r.modal) {
    modal.push_back({{"point", m.id}, {"speed_rpm", m.speed_rpm}, {"fn_test_Hz", Opt(m.fn_test_Hz)},
                     {"fn_model_Hz", Opt(m.fn_model_Hz)}, {"zeta_test", Opt(m.zeta_test)},
                     {"zeta_model", Opt(m.zeta_model)}, {"fn_error_pct", Opt(m.fn_error_pct)},
                     {"zeta_error_pct", Opt(m.zeta_error_pct)}, {"fn_pass", m.fn_pass}, {"zeta_pass", m.zeta_pass}});
  }
  j["modal"] = modal;
  json per_point = json::object();
  for (size_t i = 0; i < problem.points().size(); ++i) per_point[problem.points()[i].id] = Num(r.rms_error_db_per_point[i]);
  j["rms_error_db"] = {{"overall", Num(r.rms_error_db)}, {"per_point", per_point}};
  if (problem.joint()) {  // what each build is and which free parameters it holds
    json builds = json::array();
    for (int b = 0; b < problem.num_builds(); ++b) {
      const BuildConfig& bc = problem.config().builds[static_cast<size_t>(b)];
      const CalibConfig& cfg = problem.build_config(b);
      json held = json::array(), points = json::array();
      for (const auto& fp : ps) {
        if (problem.BuildHolds(b, fp)) held.push_back(fp.name);
      }
      for (const auto& pt : problem.points()) {
        if (pt.build == b) points.push_back(pt.id);
      }
      builds.push_back({{"name", bc.name}, {"model", cfg.model_path}, {"dataset", cfg.dataset_path}, {"plan", cfg.plan_path},
                        {"points", points}, {"parameters", held}, {"fitted_model", "builds/" + bc.name + "/fitted_model.yaml"}});
    }
    j["builds"] = builds;
  }
  j["cost"] = r.cost;
  j["converged"] = r.converged;
  // FitSummary: the termination's name and one line saying why (r.termination, the best start's
  // solver text, when the summary is empty)
  j["termination"] = TerminationName(r.summary.termination);
  j["message"] = r.summary.message.empty() ? r.termination : r.summary.message;
  if (r.summary.failed_evaluations > 0) j["failed_evaluations"] = r.summary.failed_evaluations;
  if (r.summary.first_failure) j["first_failure"] = *r.summary.first_failure;
  if (!r.summary.nlopt_result.empty()) {
    j["global_search"] = {{"algorithm", ToString(problem.config().solver.global)}, {"nlopt_result", r.summary.nlopt_result},
                          {"cost", Opt(r.summary.nlopt_cost)}};
  }
  j["aic"] = Num(r.aic);
  j["bic"] = Num(r.bic);
  j["n_residuals"] = r.n;
  j["n_parameters"] = r.k;
  j["rss"] = r.rss;
  j["warnings"] = r.warnings;
  json corr = json::array();
  for (int a = 0; a < r.correlation.rows(); ++a) {
    json row = json::array();
    for (int c = 0; c < r.correlation.cols(); ++c) row.push_back(Num(r.correlation(a, c)));
    corr.push_back(row);
  }
  json names = json::array();
  for (const auto& fp : ps) names.push_back(fp.name);
  j["correlation"] = {{"parameters", names}, {"matrix", corr}};
  j["singular_values"] = r.singular_values;
  json starts = json::array();
  for (const auto& s : r.starts) {
    json st = json::object(), fin = json::object();
    for (size_t i = 0; i < ps.size(); ++i) {
      st[ps[i].name] = User(s.start_si[i], ps[i]);
      fin[ps[i].name] = User(s.value_si[i], ps[i]);
    }
    starts.push_back({{"start", st}, {"result", fin}, {"cost", s.cost}, {"converged", s.converged},
                      {"iterations", s.iterations}, {"termination", TerminationName(s.termination)},
                      {"message", s.message}});
  }
  j["starts"] = starts;
  j["best_start"] = r.best_start + 1;
  j["model_evaluations"] = r.evaluations;
  if (r.linear_evaluations > 0) j["linear_model_evaluations"] = r.linear_evaluations;  // time mode, jacobian: linear
  j["wall_time_s"] = r.wall_s;
  {  // thread seconds of the point evaluations, by stage
    const EvaluationTimes& t = r.times;
    json times = {{"model", t.mode_s}};
    if (problem.config().mode == EvalMode::Time) {
      times["linear_model"] = t.linear_s;
      times["virtual_test_setup"] = t.setup_s;
      times["periodic_search"] = t.search_s;
      times["records_from_orbits"] = t.orbit_s;
      times["settle_path"] = t.settle_run_s;
      times["processing"] = t.processing_s;
      j["virtual_test_counts"] = {
          {"periods", t.periods}, {"periodic_records", t.periodic_records}, {"settled_records", t.settled_records}};
    }
    j["evaluation_times_s"] = times;
  }
  j["mode"] = problem.config().mode == EvalMode::Linear ? "linear" : "time";
  // which model's Jacobian the solve and the standard errors used
  const auto& sc = problem.config().solver;
  j["jacobian_model"] = internal::JacobianModelName(problem.config());
  j["method"] = ToString(sc.method);
  j["targets"] = {{"fn_pct", problem.config().targets.fn_pct}, {"zeta_pct", problem.config().targets.zeta_pct}};
  if (linear_stage.first && linear_stage.second) {
    j["polish"] = "time";  // this file is the time-domain polish of the linear fit below
    j["linear_fit"] = json::parse(FitJson(*linear_stage.first, *linear_stage.second));
  }
  return j.dump(2) + "\n";
}

std::string ParametersCsv(const Problem& problem, const FitResult& r) {
  std::string s = "parameter,unit,initial,fitted,std_error,lower,upper,si_unit,fitted_si,std_error_si,lower_si,upper_si\n";
  const auto& ps = problem.parameters();
  for (size_t i = 0; i < ps.size(); ++i) {
    const auto& fp = ps[i];
    const std::string unit = fp.user_unit.empty() ? models::SiUnit(fp.quantity) : fp.user_unit;
    s += fmt::format("{},{},{:.6g},{:.6g},{},{:.6g},{:.6g},{},{:.6g},{},{:.6g},{:.6g}\n", fp.name, unit,
                     User(fp.initial_si, fp), User(r.value_si[i], fp), Csv(User(r.std_error_si[i], fp)),
                     User(fp.lower_si, fp), User(fp.upper_si, fp), models::SiUnit(fp.quantity), r.value_si[i],
                     Csv(r.std_error_si[i]), fp.lower_si, fp.upper_si);
  }
  return s;
}

std::string ModalErrorsCsv(const Problem& problem, const FitResult& r) {
  const auto& t = problem.config().targets;
  std::string s = fmt::format(
      "point,speed_rpm,fn_test_Hz,fn_model_Hz,zeta_test,zeta_model,zeta_error_pct,fn_error_pct,"
      "fn_pass_{:g}pct,zeta_pass_{:g}pct\n",
      t.fn_pct, t.zeta_pct);
  for (const auto& m : r.modal) {
    s += fmt::format("{},{:g},{},{},{},{},{},{},{},{}\n", m.id, m.speed_rpm, Csv(m.fn_test_Hz), Csv(m.fn_model_Hz),
                     Csv(m.zeta_test, "{:.4g}"), Csv(m.zeta_model, "{:.4g}"), Csv(m.zeta_error_pct, "{:.3g}"),
                     Csv(m.fn_error_pct, "{:.3g}"), m.fn_pass ? "pass" : "fail", m.zeta_pass ? "pass" : "fail");
  }
  return s;
}

std::string FormatSummary(const Problem& problem, const FitResult& r) {
  const auto& ps = problem.parameters();
  size_t wn = 32, wp = 12;  // a joint fit's names ("path@build", "build/point") are longer
  for (const auto& fp : ps) wn = std::max(wn, fp.name.size());
  for (const auto& m : r.modal) wp = std::max(wp, m.id.size());
  std::string s = fmt::format("{:<{}} {:>14} {:>12} {:>14}  {}\n", "parameter", wn, "fitted", "std_error", "initial", "unit");
  for (size_t i = 0; i < ps.size(); ++i) {
    const auto& fp = ps[i];
    s += fmt::format("{:<{}} {:>14.6g} {:>12.3g} {:>14.6g}  {}\n", fp.name, wn, User(r.value_si[i], fp),
                     User(r.std_error_si[i], fp), User(fp.initial_si, fp),
                     fp.user_unit.empty() ? models::SiUnit(fp.quantity) : fp.user_unit);
  }
  s += fmt::format("\n{:<{}} {:>10} {:>10} {:>10} {:>10} {:>10} {:>8} {:>8} {:>9}\n", "point", wp, "speed_rpm", "fn_test",
                   "fn_model", "zeta_test", "zeta_model", "fn_err%", "zeta_err%", "rms_dB");
  for (size_t i = 0; i < r.modal.size(); ++i) {
    const auto& m = r.modal[i];
    s += fmt::format("{:<{}} {:>10g} {:>10} {:>10} {:>10} {:>10} {:>8} {:>8} {:>9.3g}\n", m.id, wp, m.speed_rpm,
                     Csv(m.fn_test_Hz, "{:.4g}"), Csv(m.fn_model_Hz, "{:.4g}"), Csv(m.zeta_test, "{:.4g}"),
                     Csv(m.zeta_model, "{:.4g}"), Csv(m.fn_error_pct, "{:.2f}"), Csv(m.zeta_error_pct, "{:.2f}"),
                     r.rms_error_db_per_point[i]);
  }
  s += fmt::format("\ncost {:.6e}  rms {:.4g} dB  AIC {:.2f}  BIC {:.2f}  starts {}  evaluations {}{}  {:.3f} s\n", r.cost,
                   r.rms_error_db, r.aic, r.bic, r.starts.size(), r.evaluations,
                   r.linear_evaluations > 0 ? fmt::format(" (+ {} linear, Jacobian)", r.linear_evaluations) : std::string(),
                   r.wall_s);
  if (problem.config().mode == EvalMode::Time) s += TimeBreakdown(r);
  for (const auto& w : r.warnings) s += "warning: " + w + "\n";
  if (r.summary.first_failure) {
    s += fmt::format("{} model evaluation{} failed; the first: {}\n", r.summary.failed_evaluations,
                     r.summary.failed_evaluations == 1 ? "" : "s", *r.summary.first_failure);
  }
  s += r.converged ? fmt::format("converged ({})\n", r.termination)
                   : fmt::format("NOT CONVERGED ({}): {}\n", TerminationName(r.summary.termination),
                                 r.summary.message.empty() ? r.termination : r.summary.message);
  return s;
}

void WriteFitMat(const std::string& file, const Problem& problem, const FitResult& r, const std::string& name) {
  const double nan = std::nan("");
  const auto value = [&](const std::optional<double>& v) { return v && std::isfinite(*v) ? *v : nan; };
  // the model's TTFRF at every point as the statistics computed it at the optimum; a point that
  // could not be evaluated there gets NaN rows, as its rms in fit.json is null
  const size_t np = problem.points().size();
  if (r.model_ttfrf.size() != np) {
    throw std::logic_error(fmt::format("{}: the fit result holds {} model TTFRFs for {} points", name, r.model_ttfrf.size(), np));
  }
  const auto& model_ttfrf = r.model_ttfrf;
  data::MatWriter m(file, name);
  m.Text("calib_path", problem.config().source);
  std::string models = problem.config().model_path, datasets = problem.config().dataset_path;
  for (const auto& bc : problem.config().builds) {  // a joint fit: every build's, "; "-separated
    models += (models.empty() ? "" : "; ") + bc.model_path;
    datasets += (datasets.empty() ? "" : "; ") + bc.dataset_path;
  }
  m.Text("model_path", models);
  m.Text("dataset_path", datasets);
  m.Text("fit_mode", problem.config().mode == EvalMode::Linear ? "linear" : "time");
  m.Scalar("converged", r.converged ? 1 : 0);
  m.Text("termination", TerminationName(r.summary.termination));
  m.Scalar("cost", value(r.cost));
  m.Scalar("rss", value(r.rss));
  m.Scalar("rms_error_db", value(r.rms_error_db));
  m.Scalar("aic", value(r.aic));
  m.Scalar("bic", value(r.bic));
  m.Scalar("fn_target_pct", problem.config().targets.fn_pct);
  m.Scalar("zeta_target_pct", problem.config().targets.zeta_pct);

  // parameters: one row each, in the user's units and in SI
  const auto& ps = problem.parameters();
  std::vector<std::string> names, units, si_units;
  std::vector<double> value_u, err_u, init_u, lo_u, hi_u, value_si, err_si, knot;
  for (size_t i = 0; i < ps.size(); ++i) {
    const auto& fp = ps[i];
    names.push_back(fp.name);
    units.push_back(fp.user_unit.empty() ? models::SiUnit(fp.quantity) : fp.user_unit);
    si_units.push_back(models::SiUnit(fp.quantity));
    value_u.push_back(value(User(r.value_si[i], fp)));
    err_u.push_back(std::isfinite(r.std_error_si[i]) ? value(User(r.std_error_si[i], fp)) : nan);
    init_u.push_back(value(User(fp.initial_si, fp)));
    lo_u.push_back(value(User(fp.lower_si, fp)));
    hi_u.push_back(value(User(fp.upper_si, fp)));
    value_si.push_back(value(r.value_si[i]));
    err_si.push_back(value(r.std_error_si[i]));
    knot.push_back(fp.table_x ? *fp.table_x / models::kRpmToRadPerS : nan);
  }
  m.TextRows("param_name", names);
  m.TextRows("param_unit", units);
  m.Column("param_value", value_u);
  m.Column("param_std_error", err_u);
  m.Column("param_initial", init_u);
  m.Column("param_lower", lo_u);
  m.Column("param_upper", hi_u);
  m.TextRows("param_si_unit", si_units);
  m.Column("param_value_si", value_si);
  m.Column("param_std_error_si", err_si);
  m.Column("param_knot_rpm", knot);
  const Eigen::Index k = r.correlation.rows();
  std::vector<double> corr;
  for (Eigen::Index j = 0; j < r.correlation.cols(); ++j) {
    for (Eigen::Index i = 0; i < k; ++i) corr.push_back(std::isfinite(r.correlation(i, j)) ? r.correlation(i, j) : nan);
  }
  m.Matrix("param_correlation", static_cast<size_t>(k), static_cast<size_t>(r.correlation.cols()), corr);

  // the modal table: one row per operating point
  std::vector<std::string> ids;
  std::vector<double> speed, fn_t, fn_m, z_t, z_m, fn_e, z_e, fn_ok, z_ok, rms;
  for (size_t i = 0; i < r.modal.size(); ++i) {
    const auto& row = r.modal[i];
    ids.push_back(row.id);
    speed.push_back(row.speed_rpm);
    fn_t.push_back(value(row.fn_test_Hz));
    fn_m.push_back(value(row.fn_model_Hz));
    z_t.push_back(value(row.zeta_test));
    z_m.push_back(value(row.zeta_model));
    fn_e.push_back(value(row.fn_error_pct));
    z_e.push_back(value(row.zeta_error_pct));
    fn_ok.push_back(row.fn_pass ? 1 : 0);
    z_ok.push_back(row.zeta_pass ? 1 : 0);
    rms.push_back(i < r.rms_error_db_per_point.size() ? value(r.rms_error_db_per_point[i]) : nan);
  }
  m.TextRows("point_id", ids);
  m.Column("point_speed_rpm", speed);
  m.Column("point_rms_error_db", rms);
  m.Column("fn_test_Hz", fn_t);
  m.Column("fn_model_Hz", fn_m);
  m.Column("zeta_test", z_t);
  m.Column("zeta_model", z_m);
  m.Column("fn_error_pct", fn_e);
  m.Column("zeta_error_pct", z_e);
  m.Column("fn_pass", fn_ok);
  m.Column("zeta_pass", z_ok);

  // the TTFRFs, test and model at the fitted tones, in long form: one row per point and tone
  std::vector<double> which, f, test, model, test_ph, model_ph, coh;
  for (size_t p = 0; p < np; ++p) {
    const PointData& pt = problem.points()[p];
    const auto& t = model_ttfrf[p];
    if (t && t->magnitude.size() != pt.frequency_Hz.size()) {
      throw std::logic_error(fmt::format("{}: point {}: {} model tones for {} data tones", name, pt.id, t->magnitude.size(),
                                         pt.frequency_Hz.size()));
    }
    for (size_t i = 0; i < pt.frequency_Hz.size(); ++i) {
      which.push_back(static_cast<double>(p + 1));
      f.push_back(pt.frequency_Hz[i]);
      test.push_back(pt.measured_mag[i]);
      model.push_back(t ? t->magnitude[i] : nan);
      test_ph.push_back(pt.has_phase ? pt.phase_deg[i] : nan);
      model_ph.push_back(t && i < t->phase_deg.size() ? t->phase_deg[i] : nan);
      coh.push_back(pt.has_coherence ? pt.sqrt_coherence[i] * pt.sqrt_coherence[i] : nan);
    }
  }
  m.Column("ttfrf_point", which);
  m.Column("ttfrf_freq_Hz", f);
  m.Column("ttfrf_test", test);
  m.Column("ttfrf_model", model);
  m.Column("ttfrf_test_phase_deg", test_ph);
  m.Column("ttfrf_model_phase_deg", model_ph);
  m.Column("ttfrf_coherence", coh);
  m.Close();
}

void WriteFitOutputs(const std::string& dir, const Problem& problem, const FitResult& result,
                     const std::pair<const Problem*, const FitResult*>& linear_stage) {
  std::filesystem::create_directories(dir);
  const std::filesystem::path d(dir);
  WriteAtomic(d / "parameters.csv", ParametersCsv(problem, result));
  WriteAtomic(d / "modal_errors.csv", ModalErrorsCsv(problem, result));
  WriteAtomic(d / "fit.json", FitJson(problem, result, linear_stage));
  {
    const std::filesystem::path mat = d / "fit.mat", tmp = d / "fit.mat.tmp";
    try {
      WriteFitMat(tmp.string(), problem, result, mat.string());
      std::filesystem::rename(tmp, mat);
    } catch (...) {
      std::error_code ec;
      std::filesystem::remove(tmp, ec);
      throw;
    }
  }
  // last: a fitted value the model file has no place for throws (naming it) after the fit's
  // numbers are safe in fit.json. A joint fit: one fitted model per build, in builds/NAME/.
  if (!problem.joint()) {
    WriteAtomic(d / "fitted_model.yaml", FittedModelYaml(problem, result.full_params_si, (d / "fitted_model.yaml").string()));
    return;
  }
  for (int b = 0; b < problem.num_builds(); ++b) {
    const std::filesystem::path bd = d / "builds" / problem.config().builds[static_cast<size_t>(b)].name;
    std::filesystem::create_directories(bd);
    WriteAtomic(bd / "fitted_model.yaml", FittedBuildModelYaml(problem, b, result.full_params_si, (bd / "fitted_model.yaml").string()));
  }
}

}  // namespace ttfit::calibration
