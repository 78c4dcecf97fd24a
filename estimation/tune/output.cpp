// The tuner's outputs (docs/tune_format.md "Outputs").
#include "common/atomic_file.hpp"
#include "common/provenance.hpp"
#include "estimation/tune/tune.hpp"
#include "models/linear.hpp"
#include "models/model_writer.hpp"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace ttfit::tune {
namespace {

double User(const DesignParameter& p, double si) { return models::FromSi(si, p.unit, p.quantity); }

// JSON has no infinity or NaN: null.
nlohmann::json Num(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

nlohmann::json PeaksJson(const std::vector<Peak>& peaks) {
  nlohmann::json a = nlohmann::json::array();
  for (const auto& p : peaks) a.push_back({{"frequency_Hz", p.frequency_Hz}, {"db", p.db}, {"at_band_edge", p.at_band_edge}});
  return a;
}

nlohmann::json ModesJson(const Tuner& t, const std::vector<double>& design, size_t p) {
  nlohmann::json a = nlohmann::json::array();
  try {
    for (const auto& [fn, zeta] : t.Modes(design, p)) a.push_back({{"fn_Hz", fn}, {"zeta", zeta}});
  } catch (const std::exception&) {
    return nullptr;
  }
  return a;
}

bool AtBound(const DesignParameter& p, double v) {
  const double w = p.upper_si - p.lower_si;
  return v <= p.lower_si + 1e-6 * w || v >= p.upper_si - 1e-6 * w;
}

std::string Csv(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

// The frequencies the TTFRF is written at for point p: the band's grid, or for an orders
// objective 400 frequencies from half the lowest to 1.5 x the highest order's frequency.
std::vector<double> PlotFrequencies(const Tuner& t, size_t p) {
  const auto& c = t.config();
  if (c.objective != ObjectiveKind::Orders) return t.grid_Hz();
  const double s = c.points[p].speed_rpm / 60.0;
  const auto [lo, hi] = std::minmax_element(c.orders.begin(), c.orders.end());
  return models::LinearFrequencies(0.5 * *lo * s, 1.5 * *hi * s, 400);
}

}  // namespace

std::string TuneJson(const Tuner& t, const TuneResult& r) {
  const auto& c = t.config();
  nlohmann::json j;
  j["format"] = "ttfit-tune";
  j["version"] = 1;
  j["ttfit_version"] = TtfitVersion();
  j["tune"] = c.source;
  j["model"] = c.model_path;
  nlohmann::json ob{{"kind", ToString(c.objective)}, {"unit", "dB"}};
  if (c.band) ob["band_Hz"] = {c.band->lo_Hz, c.band->hi_Hz};
  if (!c.orders.empty()) ob["orders"] = c.orders;
  ob["resolution"] = c.resolution;
  j["objective"] = ob;
  j["initial_db"] = r.before.objective_db;
  j["tuned_db"] = r.after.objective_db;
  j["improvement_db"] = r.before.objective_db - r.after.objective_db;
  j["feasible"] = r.feasible;
  nlohmann::json ps = nlohmann::json::array();
  for (size_t i = 0; i < c.parameters.size(); ++i) {
    const auto& p = c.parameters[i];
    ps.push_back({{"path", p.path},
                  {"unit", p.unit},
                  {"lower", User(p, p.lower_si)},
                  {"upper", User(p, p.upper_si)},
                  {"initial", User(p, r.initial_si[i])},
                  {"tuned", User(p, r.tuned_si[i])},
                  {"tuned_si", r.tuned_si[i]},
                  {"scale", p.scale == Scale::Log ? "log" : "linear"},
                  {"tolerance", p.tolerance_relative ? fmt::format("{} %", p.tolerance * 100)
                                                     : fmt::format("{} {}", User(p, p.tolerance), p.unit)},
                  {"at_bound", AtBound(p, r.tuned_si[i])}});
  }
  j["parameters"] = ps;
  nlohmann::json pts = nlohmann::json::array();
  std::vector<std::vector<double>> plot_f(c.points.size());
  for (size_t p = 0; p < c.points.size(); ++p) plot_f[p] = PlotFrequencies(t, p);
  const auto plot_before = t.MagnitudeDb(r.initial_si, plot_f), plot_after = t.MagnitudeDb(r.tuned_si, plot_f);
  for (size_t p = 0; p < c.points.size(); ++p) {
    const auto& pt = c.points[p];
    pts.push_back({{"label", pt.label},
                   {"speed_rpm", pt.speed_rpm},
                   {"mean_torque_Nm", pt.mean_torque_Nm},
                   {"amplitude_Nm", pt.amplitude_Nm},
                   {"clutch", pt.clutch_open ? "open" : "locked"},
                   {"initial_db", r.before.points[p].db},
                   {"tuned_db", r.after.points[p].db},
                   {"initial_frequency_Hz", r.before.points[p].frequency_Hz},
                   {"tuned_frequency_Hz", r.after.points[p].frequency_Hz},
                   {"initial_peaks", PeaksJson(r.before.points[p].peaks)},
                   {"tuned_peaks", PeaksJson(r.after.points[p].peaks)},
                   {"initial_modes", ModesJson(t, r.initial_si, p)},
                   {"tuned_modes", ModesJson(t, r.tuned_si, p)},
                   {"ttfrf", {{"frequency_Hz", plot_f[p]}, {"initial_db", plot_before[p]}, {"tuned_db", plot_after[p]}}}});
  }
  j["points"] = pts;
  nlohmann::json cs = nlohmann::json::array();
  for (size_t i = 0; i < c.constraints.size(); ++i) {
    cs.push_back({{"constraint", c.constraints[i].text},
                  {"initial_value", r.before.constraints[i]},
                  {"tuned_value", r.after.constraints[i]},
                  {"holds", r.after.constraints[i] <= kFeasible}});
  }
  j["constraints"] = cs;
  nlohmann::json rb = nlohmann::json::array();
  for (const auto& row : r.robustness) {
    nlohmann::json e{{"parameter", row.parameter},
                     {"objective_low_db", Num(row.objective_low_db)},
                     {"objective_high_db", Num(row.objective_high_db)},
                     {"worst_change_db", Num(row.worst_change_db)},
                     {"constraints_hold", row.constraints_hold}};
    if (row.corner >= 0) e["corner"] = row.corner;
    e["failed"] = row.failed;
    if (!row.note.empty()) e["note"] = row.note;
    rb.push_back(e);
  }
  j["robustness"] = rb;
  nlohmann::json starts = nlohmann::json::array();
  for (const auto& s : r.starts) {
    starts.push_back({{"origin", s.origin},
                      {"start_db", Num(s.start_objective_db)},
                      {"end_db", Num(s.objective_db)},
                      {"max_violation", s.max_violation},
                      {"evaluations", s.evaluations},
                      {"result", s.result}});
  }
  nlohmann::json solver{{"global", ToString(c.solver.global)},
                        {"local", ToString(c.solver.local)},
                        {"starts", starts},
                        {"best_start", r.best_start + 1},
                        {"evaluations", r.evaluations},
                        {"seconds", r.seconds}};
  if (!r.global_result.empty()) solver["global_result"] = r.global_result;
  if (r.global_objective_db) solver["global_db"] = *r.global_objective_db;
  j["solver"] = solver;
  if (r.confirmation) {
    const auto& cf = *r.confirmation;
    nlohmann::json cp = nlohmann::json::array();
    for (const auto& p : cf.points) {
      cp.push_back({{"label", p.label},
                    {"speed_rpm", p.speed_rpm},
                    {"linear_initial_db", p.linear_initial_db},
                    {"linear_tuned_db", p.linear_tuned_db},
                    {"test_initial_db", p.test_initial_db},
                    {"test_tuned_db", p.test_tuned_db}});
    }
    j["confirmation"] = {{"plan", cf.plan},
                         {"linear_initial_db", cf.linear_initial_db},
                         {"linear_tuned_db", cf.linear_tuned_db},
                         {"test_initial_db", cf.test_initial_db},
                         {"test_tuned_db", cf.test_tuned_db},
                         {"seconds", cf.seconds},
                         {"points", cp}};
  }
  return j.dump(2) + "\n";
}

std::string TunedValuesCsv(const Tuner& t, const TuneResult& r) {
  std::string s = "parameter,unit,lower,upper,initial,tuned,at_bound\n";
  const auto& ps = t.config().parameters;
  for (size_t i = 0; i < ps.size(); ++i) {
    const auto& p = ps[i];
    s += fmt::format("{},{},{},{},{},{},{}\n", Csv(p.path), Csv(p.unit), models::RoundTripNumber(User(p, p.lower_si)),
                     models::RoundTripNumber(User(p, p.upper_si)), models::RoundTripNumber(User(p, r.initial_si[i])),
                     models::RoundTripNumber(User(p, r.tuned_si[i])), AtBound(p, r.tuned_si[i]) ? "true" : "false");
  }
  return s;
}

std::string PointsCsv(const Tuner& t, const TuneResult& r) {
  std::string s = "point,speed_rpm,mean_torque_Nm,amplitude_Nm,initial_db,tuned_db,initial_frequency_Hz,tuned_frequency_Hz\n";
  const auto& pts = t.config().points;
  for (size_t p = 0; p < pts.size(); ++p) {
    s += fmt::format("{},{},{},{},{},{},{},{}\n", Csv(pts[p].label), models::RoundTripNumber(pts[p].speed_rpm),
                     models::RoundTripNumber(pts[p].mean_torque_Nm), models::RoundTripNumber(pts[p].amplitude_Nm),
                     models::RoundTripNumber(r.before.points[p].db), models::RoundTripNumber(r.after.points[p].db),
                     models::RoundTripNumber(r.before.points[p].frequency_Hz),
                     models::RoundTripNumber(r.after.points[p].frequency_Hz));
  }
  return s;
}

std::string RobustnessCsv(const Tuner& t, const TuneResult& r) {
  (void)t;
  std::string s = "parameter,objective_low_db,objective_high_db,worst_change_db,constraints_hold\n";
  auto num = [](double v) { return std::isfinite(v) ? models::RoundTripNumber(v) : std::string(); };
  for (const auto& row : r.robustness) {
    s += fmt::format("{},{},{},{},{}\n", Csv(row.parameter), num(row.objective_low_db), num(row.objective_high_db),
                     num(row.worst_change_db), row.constraints_hold ? "true" : "false");
  }
  return s;
}

std::string TtfrfCsv(const Tuner& t, const TuneResult& r) {
  const auto& pts = t.config().points;
  std::vector<std::vector<double>> f(pts.size());
  for (size_t p = 0; p < pts.size(); ++p) f[p] = PlotFrequencies(t, p);
  const auto before = t.MagnitudeDb(r.initial_si, f), after = t.MagnitudeDb(r.tuned_si, f);
  std::string s = "point,frequency_Hz,initial_db,tuned_db\n";
  for (size_t p = 0; p < pts.size(); ++p) {
    for (size_t i = 0; i < f[p].size(); ++i) {
      s += fmt::format("{},{},{},{}\n", Csv(pts[p].label), models::RoundTripNumber(f[p][i]), models::RoundTripNumber(before[p][i]),
                       models::RoundTripNumber(after[p][i]));
    }
  }
  return s;
}

std::string ConfirmCsv(const TuneResult& r) {
  std::string s = "point,speed_rpm,linear_initial_db,linear_tuned_db,test_initial_db,test_tuned_db\n";
  if (!r.confirmation) return s;
  for (const auto& p : r.confirmation->points) {
    s += fmt::format("{},{},{},{},{},{}\n", Csv(p.label), models::RoundTripNumber(p.speed_rpm),
                     models::RoundTripNumber(p.linear_initial_db), models::RoundTripNumber(p.linear_tuned_db),
                     models::RoundTripNumber(p.test_initial_db), models::RoundTripNumber(p.test_tuned_db));
  }
  return s;
}

std::string TunedModelYaml(const Tuner& t, const TuneResult& r, const std::string& written_to) {
  const auto& c = t.config();
  std::ifstream in(c.model_path, std::ios::binary);
  if (!in) throw std::runtime_error(fmt::format("{}: cannot read the model file to write the tuned model", c.model_path));
  std::ostringstream ss;
  ss << in.rdbuf();
  const std::string header = fmt::format("Tuned by ttfit tune {} from {}: {} objective {:.4f} dB -> {:.4f} dB", TtfitVersion(),
                                         std::filesystem::path(c.source).filename().string(), ToString(c.objective),
                                         r.before.objective_db, r.after.objective_db);
  return models::WriteParameterValues(ss.str(), c.model_path, t.FullParameters(r.tuned_si), header, written_to);
}

std::string FormatTuneSummary(const Tuner& t, const TuneResult& r) {
  const auto& c = t.config();
  std::string s = fmt::format("{} objective ({}{}): {:.3f} dB -> {:.3f} dB ({:+.3f} dB){}\n", ToString(c.objective),
                              c.objective == ObjectiveKind::Orders ? "orders" : "band",
                              c.band ? fmt::format(" {}-{} Hz", c.band->lo_Hz, c.band->hi_Hz) : std::string(),
                              r.before.objective_db, r.after.objective_db, r.after.objective_db - r.before.objective_db,
                              r.feasible ? "" : "  CONSTRAINT VIOLATED");
  size_t w = 9;
  for (const auto& p : c.parameters) w = std::max(w, p.path.size());
  s += fmt::format("  {:<{}}  {:>12}  {:>12}  {:<12}  {}\n", "parameter", w, "initial", "tuned", "unit", "range");
  for (size_t i = 0; i < c.parameters.size(); ++i) {
    const auto& p = c.parameters[i];
    s += fmt::format("  {:<{}}  {:>12.6g}  {:>12.6g}  {:<12}  [{:.6g}, {:.6g}]{}\n", p.path, w, User(p, r.initial_si[i]),
                     User(p, r.tuned_si[i]), p.unit.empty() ? "-" : p.unit, User(p, p.lower_si), User(p, p.upper_si),
                     AtBound(p, r.tuned_si[i]) ? "  at bound" : "");
  }
  size_t lw = 5;
  for (const auto& p : c.points) lw = std::max(lw, p.label.size());
  s += fmt::format("  {:<{}}  {:>10}  {:>10}  {:>12}\n", "point", lw, "initial dB", "tuned dB", "at Hz");
  for (size_t p = 0; p < c.points.size(); ++p) {
    s += fmt::format("  {:<{}}  {:>10.3f}  {:>10.3f}  {:>12.4f}\n", c.points[p].label, lw, r.before.points[p].db,
                     r.after.points[p].db, r.after.points[p].frequency_Hz);
  }
  for (size_t i = 0; i < c.constraints.size(); ++i) {
    s += fmt::format("  constraint {}: {} ({:.4g})\n", c.constraints[i].text, r.after.constraints[i] <= kFeasible ? "holds" : "VIOLATED",
                     r.after.constraints[i]);
  }
  if (r.confirmation) {
    const auto& cf = *r.confirmation;
    s += fmt::format("  virtual test ({}): {:.3f} dB -> {:.3f} dB; linear model on the same tones {:.3f} dB -> {:.3f} dB\n",
                     std::filesystem::path(cf.plan).filename().string(), cf.test_initial_db, cf.test_tuned_db,
                     cf.linear_initial_db, cf.linear_tuned_db);
  }
  for (const auto& row : r.robustness) {
    if (row.failed) {
      s += fmt::format("  robustness {:<{}}  not evaluated: {}\n", row.parameter, w, row.note);
      continue;
    }
    s += fmt::format("  robustness {:<{}}  worst {:+.3f} dB{}\n", row.parameter, w, row.worst_change_db,
                     row.constraints_hold ? "" : "  (a constraint fails)");
  }
  return s;
}

void WriteTuneOutputs(const std::string& dir, const Tuner& t, const TuneResult& r) {
  std::filesystem::create_directories(dir);
  const std::filesystem::path d(dir);
  WriteFileAtomically((d / "tuned_values.csv").string(), TunedValuesCsv(t, r));
  WriteFileAtomically((d / "points.csv").string(), PointsCsv(t, r));
  WriteFileAtomically((d / "robustness.csv").string(), RobustnessCsv(t, r));
  WriteFileAtomically((d / "ttfrf.csv").string(), TtfrfCsv(t, r));
  if (r.confirmation) WriteFileAtomically((d / "confirm.csv").string(), ConfirmCsv(r));
  WriteFileAtomically((d / "tune.json").string(), TuneJson(t, r));
  WriteFileAtomically((d / "tuned_model.yaml").string(), TunedModelYaml(t, r, (d / "tuned_model.yaml").string()));
}

}  // namespace ttfit::tune
