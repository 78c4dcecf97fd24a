// The HTML report of an output folder (report.hpp, docs/report.md). Reads result files only.
#include "report/report.hpp"
#include "common/percent.hpp"

#include "common/provenance.hpp"
#include "report/assets.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <optional>
#include <set>
#include <stdexcept>

namespace ttfit::report {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::ordered_json;

// Colours of the operating points (one per point, repeated after ten) and of test / model.
constexpr const char* kPalette[] = {"#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e",
                                    "#8c564b", "#e377c2", "#17becf", "#7f7f7f", "#bcbd22"};
constexpr const char* kTestColour = "#222222";
constexpr const char* kModelColour = "#d62728";
constexpr double kRpmPerHz = 60.0;

const char* Colour(size_t i) { return kPalette[i % std::size(kPalette)]; }

std::string ReadText(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  if (!in) throw std::invalid_argument(p.string() + ": cannot be read");
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

std::optional<json> ReadJson(const fs::path& p, bool required) {
  std::error_code ec;
  if (!fs::is_regular_file(p, ec)) {
    if (required) throw std::invalid_argument(p.string() + ": missing (not an output folder of this kind?)");
    return std::nullopt;
  }
  try {
    return json::parse(ReadText(p));
  } catch (const json::exception& e) {
    throw std::invalid_argument(fmt::format("{}: not valid JSON: {}", p.string(), e.what()));
  }
}

// A member that must be there, with the type the report needs.
const json& Need(const json& j, const char* key, const fs::path& file, json::value_t type) {
  const auto it = j.find(key);
  const auto same = [&](const json& v) {
    if (type == json::value_t::number_float) return v.is_number();
    return v.type() == type;
  };
  if (it == j.end() || !same(*it)) {
    throw std::invalid_argument(fmt::format("{}: key '{}' {}", file.string(), key,
                                            it == j.end() ? "missing" : "has the wrong type"));
  }
  return *it;
}

std::optional<double> Number(const json& j, const char* key) {
  const auto it = j.find(key);
  if (it == j.end() || !it->is_number()) return std::nullopt;
  const double v = it->get<double>();
  return std::isfinite(v) ? std::optional<double>(v) : std::nullopt;
}
std::string Text(const json& j, const char* key) {
  const auto it = j.find(key);
  return it != j.end() && it->is_string() ? it->get<std::string>() : std::string();
}

std::string Escape(const std::string& s) {
  std::string o;
  o.reserve(s.size());
  for (char c : s) {
    switch (c) {
      case '&': o += "&amp;"; break;
      case '<': o += "&lt;"; break;
      case '>': o += "&gt;"; break;
      case '"': o += "&quot;"; break;
      case '\'': o += "&#39;"; break;
      default: o += c;
    }
  }
  return o;
}

// A figure id (an HTML id, a file name for its SVG) from a user's name: letters, digits and
// "_.-" kept, anything else '_'.
std::string Slug(const std::string& s) {
  std::string o;
  for (unsigned char c : s) o += std::isalnum(c) || c == '_' || c == '.' || c == '-' ? static_cast<char>(c) : '_';
  if (o.empty() || o[0] == '.') o.insert(0, "x");
  return o;
}

// JSON text safe inside a <script> element.
std::string ScriptJson(const json& j) {
  std::string s = j.dump();
  std::string o;
  o.reserve(s.size());
  for (size_t i = 0; i < s.size(); ++i) {
    if (s[i] == '<') {
      o += "\\u003c";
    } else {
      o += s[i];
    }
  }
  return o;
}

// A table cell with a number: shown rounded, its full value in data-value.
std::string NumCell(std::optional<double> v, const char* format = "{:.4g}", const std::string& cls = "") {
  if (!v) return "<td class=\"na\">&ndash;</td>";
  return fmt::format("<td class=\"num{}{}\" data-value=\"{}\">{}</td>", cls.empty() ? "" : " ", cls, *v,
                     fmt::format(fmt::runtime(format), *v));
}
std::string TextCell(const std::string& s, const std::string& cls = "") {
  return fmt::format("<td{}>{}</td>", cls.empty() ? "" : " class=\"" + cls + "\"", Escape(s));
}

// "750rpm" as it is; "run_3 (750 rpm)" for an id that does not say its speed.
std::string PointLabel(const std::string& id, double speed_rpm) {
  if (id.find("rpm") != std::string::npos) return id;
  return fmt::format("{} ({:g} rpm)", id, speed_rpm);
}

json Axis(const std::string& title, const std::string& type = "linear") {
  json a = {{"title", {{"text", title}}}, {"type", type}, {"zeroline", false}, {"showgrid", true}, {"gridcolor", "#e5e5e5"}};
  return a;
}

json VerticalLine(double x, const std::string& colour, const std::string& dash, const std::string& yref = "paper") {
  return {{"type", "line"}, {"xref", "x"}, {"yref", yref}, {"x0", x}, {"x1", x}, {"y0", 0}, {"y1", 1},
          {"line", {{"color", colour}, {"width", 1.2}, {"dash", dash}}}};
}

// The page: sections of HTML and the figures report.js draws into them.
class Page {
 public:
  void Section(const std::string& id, const std::string& title, const std::string& intro = "") {
    body_ += fmt::format("<section id=\"{}\">\n<h2>{}</h2>\n", Escape(id), Escape(title));
    if (!intro.empty()) body_ += "<p class=\"intro\">" + intro + "</p>\n";
    nav_.emplace_back(id, title);
  }
  void EndSection() { body_ += "</section>\n"; }
  void Html(const std::string& html) { body_ += html; }
  // `id_base` is made a safe, unique figure id (Slug, "-2", "-3" ... on a clash).
  void Figure(const std::string& id_base, const std::string& title, json data, json layout, int height_px,
              std::optional<json> order_view = std::nullopt, const std::string& cls = "chart") {
    std::string id = Slug(id_base);
    for (int k = 2; !ids_.insert(id).second; ++k) id = Slug(id_base) + "-" + std::to_string(k);
    layout["height"] = height_px;
    layout["margin"] = {{"l", 70}, {"r", 30}, {"t", 40}, {"b", 55}};
    layout["title"] = {{"text", title}, {"font", {{"size", 14}}}};
    layout["paper_bgcolor"] = "#ffffff";
    layout["plot_bgcolor"] = "#ffffff";
    layout["hovermode"] = "closest";
    json f = {{"id", id}, {"title", title}, {"data", std::move(data)}, {"layout", std::move(layout)}};
    if (order_view) f["order"] = std::move(*order_view);
    figures_.push_back(std::move(f));
    body_ += fmt::format("<div class=\"{}\" id=\"fig-{}\" data-figure=\"{}\"></div>\n", cls, id, id);
  }
  size_t figures() const { return figures_.size(); }

  std::string Render(const std::string& title, const std::string& subtitle, const std::string& date_line) const {
    std::string nav;
    for (const auto& [id, t] : nav_) nav += fmt::format("<a href=\"#{}\">{}</a>\n", Escape(id), Escape(t));
    std::string html;
    html += "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n";
    html += "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n";
    html += "<meta name=\"generator\" content=\"ttfit report\">\n";
    html += "<title>" + Escape(title) + "</title>\n<style>\n" + std::string(ReportCss()) + "</style>\n";
    // errors are collected before anything else runs (the page's self-check reports them)
    html += "<script>window.ttfitErrors=[];window.addEventListener('error',function(e){window.ttfitErrors.push("
            "String(e.message||e));});</script>\n";
    html += "<script>\n" + std::string(ChartLibrary()) + "\n</script>\n</head>\n<body>\n";
    html += "<header>\n<h1>" + Escape(title) + "</h1>\n<p class=\"subtitle\">" + subtitle + "</p>\n</header>\n";
    html += "<nav>\n" + nav + "</nav>\n<main>\n" + body_ + "</main>\n";
    html += "<footer>\n<p id=\"report-date\">" + Escape(date_line) + "</p>\n</footer>\n";
    html += "<script type=\"application/json\" id=\"ttfit-figures\">" + ScriptJson(figures_) + "</script>\n";
    html += "<script>\n" + std::string(ReportJs()) + "\n</script>\n</body>\n</html>\n";
    return html;
  }

 private:
  std::string body_;
  std::set<std::string> ids_;
  json figures_ = json::array();
  std::vector<std::pair<std::string, std::string>> nav_;
};

// ---- test vs model ------------------------------------------------------------------------

struct Tone {
  double f = 0, measured_db = 0, model_db = 0;
  std::optional<double> sigma_db, residual_sigmas, measured_phase, model_phase, coherence;
};
struct Point {
  std::string id;
  double speed_rpm = 0;
  std::vector<Tone> tones;
  std::optional<double> fn_test, fn_model, ar_test, ar_model;  // Hz
  bool ar_in_order = false;
};

std::vector<Point> ComparePoints(const json& compare, const fs::path& file) {
  std::vector<Point> out;
  for (const json& jp : Need(compare, "points", file, json::value_t::array)) {
    Point p;
    p.id = Text(jp, "point");
    p.speed_rpm = Number(jp, "speed_rpm").value_or(0);
    for (const json& jt : Need(jp, "tones", file, json::value_t::array)) {
      Tone t;
      const auto f = Number(jt, "frequency_Hz"), m = Number(jt, "measured_db"), md = Number(jt, "model_db");
      if (!f || !m || !md) continue;  // a tone without a value is not drawn
      t.f = *f;
      t.measured_db = *m;
      t.model_db = *md;
      t.sigma_db = Number(jt, "sigma_db");
      t.residual_sigmas = Number(jt, "residual_sigmas");
      t.measured_phase = Number(jt, "measured_phase_deg");
      t.model_phase = Number(jt, "model_phase_deg");
      t.coherence = Number(jt, "coherence");
      p.tones.push_back(t);
    }
    const auto feature = [&](const char* key, const char* which) -> std::optional<double> {
      const auto it = jp.find(key);
      return it != jp.end() && it->is_object() ? Number(*it, which) : std::nullopt;
    };
    p.fn_test = feature("fn", "test");
    p.fn_model = feature("fn", "model");
    if (jp.contains("antiresonance_order")) {
      const json& ar = jp["antiresonance_order"];
      p.ar_in_order = Text(ar, "unit") == "order";
      const double to_hz = p.ar_in_order ? p.speed_rpm / kRpmPerHz : 1;
      if (auto v = Number(ar, "test")) p.ar_test = *v * to_hz;
      if (auto v = Number(ar, "model")) p.ar_model = *v * to_hz;
    }
    out.push_back(std::move(p));
  }
  return out;
}

double Mag(double db) { return std::pow(10.0, db / 20); }

// x values of a point's tones in Hz or in orders of its speed.
json Xs(const Point& p, bool order) {
  json x = json::array();
  for (const Tone& t : p.tones) x.push_back(order ? t.f / (p.speed_rpm / kRpmPerHz) : t.f);
  return x;
}

// One point's magnitude and phase, test with its uncertainty and model, with the modes.
std::pair<json, json> PointFigure(const Point& p, bool order) {
  const bool phase = std::any_of(p.tones.begin(), p.tones.end(), [](const Tone& t) { return t.measured_phase && t.model_phase; });
  json test_mag = json::array(), model_mag = json::array(), up = json::array(), down = json::array();
  json test_ph = json::array(), model_ph = json::array(), hover = json::array();
  bool any_sigma = false;
  for (const Tone& t : p.tones) {
    const double m = Mag(t.measured_db);
    test_mag.push_back(m);
    model_mag.push_back(Mag(t.model_db));
    up.push_back(t.sigma_db ? m * (Mag(*t.sigma_db) - 1) : 0.0);
    down.push_back(t.sigma_db ? m * (1 - Mag(-*t.sigma_db)) : 0.0);
    any_sigma = any_sigma || t.sigma_db.has_value();
    test_ph.push_back(t.measured_phase ? json(*t.measured_phase) : json(nullptr));
    model_ph.push_back(t.model_phase ? json(*t.model_phase) : json(nullptr));
    hover.push_back(fmt::format("{:.4g} Hz: test {:.2f} dB, model {:.2f} dB, residual {:+.2f} dB{}", t.f, t.measured_db,
                                t.model_db, t.model_db - t.measured_db,
                                t.residual_sigmas ? fmt::format(" ({:+.1f} σ)", *t.residual_sigmas) : std::string()));
  }
  const json x = Xs(p, order);
  json test = {{"type", "scatter"}, {"mode", "markers"}, {"name", "test"}, {"x", x}, {"y", test_mag},
               {"marker", {{"color", kTestColour}, {"size", 5}}}, {"text", hover}, {"hoverinfo", "text"},
               {"legendgroup", "test"}};
  if (any_sigma) {
    test["error_y"] = {{"type", "data"}, {"symmetric", false}, {"array", up}, {"arrayminus", down},
                       {"color", "#888888"}, {"thickness", 1}, {"width", 0}};
  }
  json data = json::array({test, {{"type", "scatter"}, {"mode", "lines"}, {"name", "model"}, {"x", x}, {"y", model_mag},
                                  {"line", {{"color", kModelColour}, {"width", 2}}}, {"text", hover},
                                  {"hoverinfo", "text"}, {"legendgroup", "model"}}});
  json layout;
  const std::string xtitle = order ? "order (frequency / speed)" : "frequency (Hz)";
  layout["xaxis"] = Axis(xtitle);
  layout["xaxis"]["anchor"] = phase ? "y2" : "y";
  layout["yaxis"] = Axis("|TTFRF|", "log");
  layout["legend"] = {{"orientation", "h"}, {"x", 0}, {"y", 1.12}};
  if (phase) {
    layout["yaxis"]["domain"] = {0.38, 1.0};
    layout["yaxis2"] = Axis("phase (deg)");
    layout["yaxis2"]["domain"] = {0.0, 0.30};
    data.push_back({{"type", "scatter"}, {"mode", "markers"}, {"name", "test phase"}, {"x", x}, {"y", test_ph},
                    {"yaxis", "y2"}, {"marker", {{"color", kTestColour}, {"size", 4}}}, {"showlegend", false},
                    {"legendgroup", "test"}, {"hoverinfo", "x+y"}});
    data.push_back({{"type", "scatter"}, {"mode", "lines"}, {"name", "model phase"}, {"x", x}, {"y", model_ph},
                    {"yaxis", "y2"}, {"line", {{"color", kModelColour}, {"width", 1.5}}}, {"showlegend", false},
                    {"legendgroup", "model"}, {"hoverinfo", "x+y"}});
  }
  json shapes = json::array(), notes = json::array();
  const double to_x = order ? kRpmPerHz / p.speed_rpm : 1;
  const auto mark = [&](std::optional<double> f, const std::string& colour, const std::string& dash, const std::string& label,
                        double y) {
    if (!f) return;
    shapes.push_back(VerticalLine(*f * to_x, colour, dash));
    notes.push_back({{"x", *f * to_x}, {"y", y}, {"xref", "x"}, {"yref", "paper"}, {"text", label}, {"showarrow", false},
                     {"font", {{"size", 10}, {"color", colour}}}, {"xanchor", "left"}});
  };
  mark(p.fn_test, kTestColour, "dot", p.fn_test ? fmt::format("fn test {:.2f} Hz", *p.fn_test) : "", 1.0);
  mark(p.fn_model, kModelColour, "dash", p.fn_model ? fmt::format("fn model {:.2f} Hz", *p.fn_model) : "", 0.94);
  mark(p.ar_test, kTestColour, "dot", "anti-resonance test", 0.88);
  mark(p.ar_model, kModelColour, "dash", "anti-resonance model", 0.82);
  layout["shapes"] = shapes;
  layout["annotations"] = notes;
  return {data, layout};
}

void OverlaySection(Page& page, const std::vector<Point>& points, const std::string& intro) {
  if (points.empty()) return;
  const bool orders = std::all_of(points.begin(), points.end(), [](const Point& p) { return p.speed_rpm > 0; });
  page.Section("overlay", "Test against model", intro);
  if (orders) {
    page.Html("<p class=\"toggle\">x axis: <button type=\"button\" data-axis=\"hz\" class=\"active\">frequency (Hz)"
              "</button><button type=\"button\" data-axis=\"order\">order (frequency / speed)</button></p>\n");
  }
  // every point in one panel: magnitude
  const auto all = [&](bool order) {
    json data = json::array();
    for (size_t i = 0; i < points.size(); ++i) {
      const Point& p = points[i];
      json tm = json::array(), mm = json::array();
      for (const Tone& t : p.tones) {
        tm.push_back(Mag(t.measured_db));
        mm.push_back(Mag(t.model_db));
      }
      const std::string label = PointLabel(p.id, p.speed_rpm);
      data.push_back({{"type", "scatter"}, {"mode", "markers"}, {"name", label + " test"}, {"x", Xs(p, order)}, {"y", tm},
                      {"marker", {{"color", Colour(i)}, {"size", 4}, {"symbol", "circle-open"}}}, {"legendgroup", p.id}});
      data.push_back({{"type", "scatter"}, {"mode", "lines"}, {"name", label + " model"}, {"x", Xs(p, order)}, {"y", mm},
                      {"line", {{"color", Colour(i)}, {"width", 2}}}, {"legendgroup", p.id}});
    }
    json layout = {{"xaxis", Axis(order ? "order (frequency / speed)" : "frequency (Hz)")}, {"yaxis", Axis("|TTFRF|", "log")}};
    return std::make_pair(data, layout);
  };
  auto [d, l] = all(false);
  std::optional<json> ov;
  if (orders) {
    auto [od, ol] = all(true);
    ov = json{{"data", od}, {"layout", ol}};
  }
  page.Figure("overlay-all", "All operating points: test (circles) and model (lines)", d, l, 460, ov);
  page.Html("<div class=\"grid\">\n");
  for (size_t i = 0; i < points.size(); ++i) {
    const Point& p = points[i];
    auto [pd, pl] = PointFigure(p, false);
    std::optional<json> pov;
    if (orders) {
      auto [od, ol] = PointFigure(p, true);
      pov = json{{"data", od}, {"layout", ol}};
    }
    page.Figure(fmt::format("overlay-{}", i + 1), PointLabel(p.id, p.speed_rpm), pd, pl, 420, pov, "chart half");
  }
  page.Html("</div>\n");
  page.EndSection();
}

// Residuals of every point on one frequency grid (the union of the points' tones).
json ResidualHeatmap(const std::vector<std::string>& labels, const std::vector<std::vector<double>>& freqs,
                     const std::vector<std::vector<std::optional<double>>>& values, const std::string& unit,
                     const std::string& name = "", bool visible = true) {
  std::vector<double> grid;
  for (const auto& f : freqs) grid.insert(grid.end(), f.begin(), f.end());
  std::sort(grid.begin(), grid.end());
  grid.erase(std::unique(grid.begin(), grid.end(), [](double a, double b) { return std::abs(a - b) <= 1e-9 * std::max(1.0, b); }),
             grid.end());
  json z = json::array();
  for (size_t i = 0; i < freqs.size(); ++i) {
    std::vector<std::pair<double, std::optional<double>>> tones;  // sorted by frequency
    for (size_t k = 0; k < freqs[i].size() && k < values[i].size(); ++k) tones.emplace_back(freqs[i][k], values[i][k]);
    std::sort(tones.begin(), tones.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
    json row = json::array();
    size_t k = 0;
    for (double g : grid) {
      while (k < tones.size() && tones[k].first < g - 1e-9 * std::max(1.0, g)) ++k;
      const bool here = k < tones.size() && std::abs(tones[k].first - g) <= 1e-9 * std::max(1.0, g);
      row.push_back(here && tones[k].second ? json(*tones[k].second) : json(nullptr));
    }
    z.push_back(row);
  }
  // the colours span +-the 95th percentile of |value| (at least 3 sigma or 1 dB), so a few huge
  // residuals do not wash out the rest; hovering shows every value as it is
  std::vector<double> mags;
  for (const auto& row : values) {
    for (const auto& v : row) {
      if (v) mags.push_back(std::abs(*v));
    }
  }
  double limit = unit == "dB" ? 1.0 : 3.0;
  if (!mags.empty()) {
    std::sort(mags.begin(), mags.end());
    limit = std::max(limit, mags[static_cast<size_t>(0.95 * static_cast<double>(mags.size() - 1))]);
  }
  json h = {{"type", "heatmap"}, {"x", grid}, {"y", labels}, {"z", z}, {"zmin", -limit}, {"zmax", limit},
            {"colorscale", "RdBu"}, {"reversescale", true},
            {"colorbar", {{"title", {{"text", unit == "dB" ? "dB" : "σ"}}}}}, {"hoverongaps", false},
            {"hovertemplate", "%{y}<br>%{x:.4g} Hz: %{z:.2f} " + unit + "<extra></extra>"}, {"visible", visible}};
  if (!name.empty()) h["name"] = name;
  return h;
}

void ResidualMapSection(Page& page, const std::vector<Point>& points) {
  if (points.empty()) return;
  const bool sigmas = std::all_of(points.begin(), points.end(), [](const Point& p) {
    return std::all_of(p.tones.begin(), p.tones.end(), [](const Tone& t) { return t.residual_sigmas.has_value(); });
  });
  std::vector<std::string> labels;
  std::vector<std::vector<double>> freqs;
  std::vector<std::vector<std::optional<double>>> values;
  for (const Point& p : points) {
    labels.push_back(PointLabel(p.id, p.speed_rpm));
    std::vector<double> f;
    std::vector<std::optional<double>> v;
    for (const Tone& t : p.tones) {
      f.push_back(t.f);
      v.push_back(sigmas ? t.residual_sigmas : std::optional<double>(t.model_db - t.measured_db));
    }
    freqs.push_back(f);
    values.push_back(v);
  }
  page.Section("residual-map", "Where the model fails",
               sigmas ? "Model minus test magnitude at every tone, in standard deviations of the measurement (from its "
                        "coherence): |value| above 2 is more than the measurement's noise."
                      : "Model minus test magnitude at every tone in dB (the dataset has no coherence, so no sigmas).");
  json layout = {{"xaxis", Axis("frequency (Hz)")}, {"yaxis", {{"type", "category"}, {"automargin", true}}}};
  page.Figure("residual-map", sigmas ? "Residual (σ)" : "Residual (dB)",
              json::array({ResidualHeatmap(labels, freqs, values, sigmas ? "σ" : "dB")}), layout,
              std::max(220, 60 + 40 * static_cast<int>(points.size())));
  page.EndSection();
}

// ---- modal errors -------------------------------------------------------------------------

struct ModalRow {
  std::string id;
  double speed_rpm = 0;
  std::optional<double> fn_test, fn_model, fn_err, zeta_test, zeta_model, zeta_err, rms_db;
  std::optional<double> fn_err_se, zeta_err_se;
  json fn_pass, zeta_pass;
};

void ModalSection(Page& page, const std::vector<ModalRow>& rows, std::optional<double> fn_target,
                  std::optional<double> zeta_target) {
  if (rows.empty()) return;
  page.Section("modal", "Modal errors",
               fmt::format("Natural frequency and damping ratio of the tracked mode, test against model (half-power "
                           "estimates of both TTFRFs){}.",
                           fn_target && zeta_target
                               ? fmt::format("; targets: fn within {:g} %, ζ within {:g} %", *fn_target, *zeta_target)
                               : std::string()));
  std::string t = "<table class=\"data\" id=\"modal-table\">\n<thead><tr><th>point</th><th>speed (rpm)</th><th>fn test "
                  "(Hz)</th><th>fn model (Hz)</th><th>fn error (%)</th><th>fn</th><th>ζ test</th><th>ζ model</th>"
                  "<th>ζ error (%)</th><th>ζ</th><th>rms (dB)</th></tr></thead>\n<tbody>\n";
  for (const ModalRow& r : rows) {
    t += "<tr data-point=\"" + Escape(r.id) + "\">" + TextCell(r.id) + NumCell(r.speed_rpm, "{:g}") +
         NumCell(r.fn_test, "{:.3f}") + NumCell(r.fn_model, "{:.3f}") + NumCell(r.fn_err, "{:+.2f}") +
         "<td>" + (r.fn_pass.is_boolean() ? (r.fn_pass.get<bool>() ? "<span class=\"pass\">pass</span>" : "<span class=\"fail\">fail</span>") : "&ndash;") + "</td>" +
         NumCell(r.zeta_test, "{:.4f}") + NumCell(r.zeta_model, "{:.4f}") + NumCell(r.zeta_err, "{:+.2f}") +
         "<td>" + (r.zeta_pass.is_boolean() ? (r.zeta_pass.get<bool>() ? "<span class=\"pass\">pass</span>" : "<span class=\"fail\">fail</span>") : "&ndash;") + "</td>" +
         NumCell(r.rms_db, "{:.3f}") + "</tr>\n";
  }
  t += "</tbody>\n</table>\n";
  page.Html(t);
  json data = json::array();
  const auto series = [&](const char* name, auto value, auto se, const char* colour, const char* symbol) {
    json x = json::array(), y = json::array(), e = json::array();
    bool any_se = false;
    for (const ModalRow& r : rows) {
      const std::optional<double> v = value(r);
      if (!v) continue;
      x.push_back(r.speed_rpm);
      y.push_back(*v);
      const std::optional<double> s = se(r);
      e.push_back(s ? *s : 0.0);
      any_se = any_se || s.has_value();
    }
    json tr = {{"type", "scatter"}, {"mode", "lines+markers"}, {"name", name}, {"x", x}, {"y", y},
               {"marker", {{"color", colour}, {"size", 8}, {"symbol", symbol}}}, {"line", {{"color", colour}}}};
    if (any_se) tr["error_y"] = {{"type", "data"}, {"array", e}, {"color", colour}};
    data.push_back(tr);
  };
  series("fn error (%)", [](const ModalRow& r) { return r.fn_err; }, [](const ModalRow& r) { return r.fn_err_se; },
         "#1f77b4", "circle");
  series("ζ error (%)", [](const ModalRow& r) { return r.zeta_err; }, [](const ModalRow& r) { return r.zeta_err_se; },
         "#ff7f0e", "square");
  json shapes = json::array();
  const auto band = [&](std::optional<double> target, const char* colour) {
    if (!target) return;
    for (double s : {*target, -*target}) {
      shapes.push_back({{"type", "line"}, {"xref", "paper"}, {"x0", 0}, {"x1", 1}, {"y0", s}, {"y1", s},
                        {"line", {{"color", colour}, {"dash", "dot"}, {"width", 1}}}});
    }
  };
  band(fn_target, "#1f77b4");
  band(zeta_target, "#ff7f0e");
  json layout = {{"xaxis", Axis("speed (rpm)")}, {"yaxis", Axis("model − test (%)")}, {"shapes", shapes},
                 {"legend", {{"orientation", "h"}, {"x", 0}, {"y", 1.15}}}};
  page.Figure("feature-errors", "fn and ζ error against speed (dotted: the targets)", data, layout, 360);
  page.EndSection();
}

std::vector<ModalRow> ModalFromFit(const json& fit, const fs::path& file) {
  std::vector<ModalRow> rows;
  const json& modal = Need(fit, "modal", file, json::value_t::array);
  // rms per point: fit.json keys it by the point's id
  const json* per_point = nullptr;
  if (fit.contains("rms_error_db") && fit["rms_error_db"].is_object() && fit["rms_error_db"].contains("per_point")) {
    per_point = &fit["rms_error_db"]["per_point"];
  }
  for (size_t i = 0; i < modal.size(); ++i) {
    const json& m = modal[i];
    ModalRow r;
    r.id = Text(m, "point");
    r.speed_rpm = Number(m, "speed_rpm").value_or(0);
    r.fn_test = Number(m, "fn_test_Hz");
    r.fn_model = Number(m, "fn_model_Hz");
    r.fn_err = Number(m, "fn_error_pct");
    r.zeta_test = Number(m, "zeta_test");
    r.zeta_model = Number(m, "zeta_model");
    r.zeta_err = Number(m, "zeta_error_pct");
    r.fn_pass = m.value("fn_pass", json(nullptr));
    r.zeta_pass = m.value("zeta_pass", json(nullptr));
    if (per_point && per_point->is_object() && per_point->contains(r.id)) {
      r.rms_db = Number(*per_point, r.id.c_str());
    } else if (per_point && per_point->is_array() && i < per_point->size() && (*per_point)[i].is_number()) {
      r.rms_db = (*per_point)[i].get<double>();
    }
    rows.push_back(r);
  }
  return rows;
}

std::vector<ModalRow> ModalFromCompare(const json& compare, const fs::path& file) {
  std::vector<ModalRow> rows;
  for (const json& p : Need(compare, "points", file, json::value_t::array)) {
    ModalRow r;
    r.id = Text(p, "point");
    r.speed_rpm = Number(p, "speed_rpm").value_or(0);
    const auto f = [&](const char* key, const char* which) -> std::optional<double> {
      return p.contains(key) && p[key].is_object() ? Number(p[key], which) : std::nullopt;
    };
    r.fn_test = f("fn", "test");
    r.fn_model = f("fn", "model");
    r.fn_err = f("fn", "error");
    r.fn_err_se = f("fn", "error_std_error");
    r.zeta_test = f("zeta", "test");
    r.zeta_model = f("zeta", "model");
    r.zeta_err = f("zeta", "error");
    r.zeta_err_se = f("zeta", "error_std_error");
    r.fn_pass = p.value("fn_pass", json(nullptr));
    r.zeta_pass = p.value("zeta_pass", json(nullptr));
    r.rms_db = Number(p, "rms_db");
    rows.push_back(r);
  }
  return rows;
}

// ---- parameters ---------------------------------------------------------------------------

// fit.json's parameters in the fit's order (its correlation list), with their flags.
void ParameterSection(Page& page, const json& fit, const fs::path& file) {
  const json& params = Need(fit, "parameters", file, json::value_t::object);
  std::vector<std::string> order;
  if (fit.contains("correlation") && fit["correlation"].contains("parameters")) {
    for (const json& n : fit["correlation"]["parameters"]) order.push_back(n.get<std::string>());
  }
  for (const auto& [name, v] : params.items()) {
    if (std::find(order.begin(), order.end(), name) == order.end()) order.push_back(name);
  }
  page.Section("parameters", "Fitted parameters",
               "In the calibration's units, with standard errors from the Jacobian at the optimum. Flags: <b>at bound</b> "
               "(the value sits on a bound: the optimum may lie beyond it), <b>poorly identified</b> (standard error above "
               "half the value, or none).");
  std::string t = "<table class=\"data\" id=\"parameter-table\">\n<thead><tr><th>parameter</th><th>value</th><th>std "
                  "error</th><th>unit</th><th>lower</th><th>upper</th><th>initial</th><th>flags</th></tr></thead>\n"
                  "<tbody>\n";
  std::map<std::string, std::vector<std::string>> tables;  // prefix -> knot names, for the tables against speed
  for (const std::string& name : order) {
    if (!params.contains(name)) continue;
    const json& p = params[name];
    const auto value = Number(p, "value"), se = Number(p, "std_error"), lo = Number(p, "lower"), hi = Number(p, "upper");
    std::vector<std::string> flags;  // the fit's own (fit.json "flags")
    if (p.contains("flags") && p["flags"].is_array()) {
      for (const json& fl : p["flags"]) {
        if (fl.is_string()) flags.push_back(fl.get<std::string>());
      }
    }
    std::string f;
    for (const auto& s : flags) f += (f.empty() ? "" : ", ") + s;
    t += "<tr data-parameter=\"" + Escape(name) + "\">" + TextCell(name, "name") + NumCell(value) + NumCell(se, "{:.2g}") +
         TextCell(Text(p, "unit")) + NumCell(lo) + NumCell(hi) + NumCell(Number(p, "initial")) +
         TextCell(f, flags.empty() ? "" : "flag") + "</tr>\n";
    if (p.contains("knot_rpm")) tables[name.substr(0, name.find('['))].push_back(name);
  }
  t += "</tbody>\n</table>\n";
  page.Html(t);
  if (fit.contains("warnings") && fit["warnings"].is_array() && !fit["warnings"].empty()) {
    std::string w = "<ul class=\"warnings\">\n";
    for (const json& s : fit["warnings"]) w += "<li>" + Escape(s.is_string() ? s.get<std::string>() : s.dump()) + "</li>\n";
    page.Html(w + "</ul>\n");
  }
  // tables against speed with their ±1 standard error band
  for (const auto& [prefix, knots] : tables) {
    std::vector<std::tuple<double, double, double>> pts;  // rpm, value, se
    std::string unit;
    for (const std::string& k : knots) {
      const json& p = params[k];
      const auto v = Number(p, "value"), rpm = Number(p, "knot_rpm");
      if (!v || !rpm) continue;
      pts.emplace_back(*rpm, *v, Number(p, "std_error").value_or(0));
      unit = Text(p, "unit");
    }
    std::sort(pts.begin(), pts.end());
    json x = json::array(), y = json::array(), yu = json::array(), yl = json::array();
    for (const auto& [r, v, s] : pts) {
      x.push_back(r);
      y.push_back(v);
      yu.push_back(v + s);
      yl.push_back(v - s);
    }
    json data = json::array(
        {{{"type", "scatter"}, {"mode", "lines"}, {"x", x}, {"y", yl}, {"line", {{"width", 0}}}, {"showlegend", false},
          {"hoverinfo", "skip"}, {"name", "-1 σ"}},
         {{"type", "scatter"}, {"mode", "lines"}, {"x", x}, {"y", yu}, {"fill", "tonexty"},
          {"fillcolor", "rgba(31,119,180,0.2)"}, {"line", {{"width", 0}}}, {"name", "±1 std error"}, {"hoverinfo", "skip"}},
         {{"type", "scatter"}, {"mode", "lines+markers"}, {"x", x}, {"y", y}, {"name", prefix},
          {"line", {{"color", "#1f77b4"}}}, {"marker", {{"size", 8}}}}});
    json layout = {{"xaxis", Axis("speed (rpm)")}, {"yaxis", Axis(prefix + (unit.empty() ? "" : " (" + unit + ")"))},
                   {"legend", {{"orientation", "h"}, {"x", 0}, {"y", 1.15}}}};
    page.Figure("table-" + prefix, prefix + " against speed", data, layout, 340);
  }
  if (fit.contains("correlation") && fit["correlation"].contains("matrix") && order.size() > 1) {
    const json& names = fit["correlation"]["parameters"];
    const json& m = fit["correlation"]["matrix"];
    json z = json::array();
    for (const json& row : m) {
      json r = json::array();
      for (const json& v : row) r.push_back(v.is_number() && std::isfinite(v.get<double>()) ? v : json(nullptr));
      z.push_back(r);
    }
    json data = json::array({{{"type", "heatmap"}, {"x", names}, {"y", names}, {"z", z}, {"zmin", -1}, {"zmax", 1},
                              {"colorscale", "RdBu"}, {"reversescale", true}, {"texttemplate", "%{z:.2f}"},
                              {"hovertemplate", "%{y} / %{x}: %{z:.3f}<extra></extra>"}}});
    json layout = {{"xaxis", {{"automargin", true}, {"tickangle", -40}}},
                   {"yaxis", {{"automargin", true}, {"autorange", "reversed"}}}};
    const int n = static_cast<int>(names.size());
    page.Figure("correlation", "Correlation of the fitted parameters", data, layout, std::max(320, 140 + 28 * n));
  }
  page.EndSection();
}

// The fit's solver summary: cost, rms, AIC/BIC, termination, time.
void FitSummarySection(Page& page, const json& fit) {
  page.Section("summary", "Solver");
  std::string t = "<table class=\"kv\" id=\"fit-summary\">\n";
  const auto row = [&](const std::string& k, const std::string& cell) { t += "<tr><th>" + Escape(k) + "</th>" + cell + "</tr>\n"; };
  row("mode", TextCell(Text(fit, "mode") + (fit.contains("polish") ? " (time-domain polish of the linear fit)" : "")));
  row("converged", TextCell(fit.value("converged", false) ? "yes" : "no", fit.value("converged", false) ? "pass" : "fail"));
  row("termination", TextCell(Text(fit, "termination") + (Text(fit, "message").empty() ? "" : ": " + Text(fit, "message"))));
  if (fit.contains("rms_error_db") && fit["rms_error_db"].is_object()) row("rms error (dB)", NumCell(Number(fit["rms_error_db"], "overall"), "{:.4f}"));
  row("cost", NumCell(Number(fit, "cost")));
  row("AIC", NumCell(Number(fit, "aic"), "{:.2f}"));
  row("BIC", NumCell(Number(fit, "bic"), "{:.2f}"));
  row("residuals", NumCell(Number(fit, "n_residuals"), "{:g}"));
  row("free parameters", NumCell(Number(fit, "n_parameters"), "{:g}"));
  row("model evaluations", NumCell(Number(fit, "model_evaluations"), "{:g}"));
  row("wall time (s)", NumCell(Number(fit, "wall_time_s"), "{:.1f}"));
  t += "</table>\n";
  page.Html(t);
  page.EndSection();
}

// ---- compare: flags, trends, worst regions --------------------------------------------------

void FindingsSection(Page& page, const json& compare) {
  std::string html;
  const auto list = [&](const char* key, const char* title) {
    if (!compare.contains(key) || !compare[key].is_array() || compare[key].empty()) return;
    html += fmt::format("<h3>{}</h3>\n<ul class=\"findings\" id=\"{}\">\n", title, key);
    for (const json& e : compare[key]) {
      std::string s = Text(e, "sentence");
      if (s.empty() && e.contains("f_lo_Hz")) {
        s = fmt::format("{} ({:g} rpm): {:.4g}–{:.4g} Hz, {} tones, mean residual {:+.2f} dB", Text(e, "point"),
                        Number(e, "speed_rpm").value_or(0), Number(e, "f_lo_Hz").value_or(0),
                        Number(e, "f_hi_Hz").value_or(0), e.value("tones", 0), Number(e, "mean_residual_db").value_or(0));
        if (auto sg = Number(e, "mean_residual_sigmas")) s += fmt::format(" ({:+.1f} σ)", *sg);
      }
      html += "<li>" + Escape(s) + "</li>\n";
    }
    html += "</ul>\n";
  };
  list("worst_regions", "Worst frequency regions");
  list("trends", "Trends over speed");
  list("trends_over_speed_ratio", "Trends over speed ratio");
  list("flags", "Flags");
  if (html.empty()) return;
  page.Section("findings", "Findings", "What ttfit compare found in the residuals (docs/compare.md).");
  page.Html(html);
  page.EndSection();
}

// ---- diagnosis ----------------------------------------------------------------------------

struct StageMap {
  std::vector<std::string> labels;
  std::vector<std::vector<double>> freqs;
  std::vector<std::vector<std::optional<double>>> values;
  std::vector<double> rms;
};

std::optional<StageMap> MapOf(const json& fit) {
  if (!fit.contains("points") || !fit["points"].is_array()) return std::nullopt;
  StageMap m;
  for (const json& p : fit["points"]) {
    if (!p.contains("residual_db") || !p.contains("tones_Hz")) return std::nullopt;
    m.labels.push_back(PointLabel(Text(p, "id"), Number(p, "speed_rpm").value_or(0)));
    std::vector<double> f;
    std::vector<std::optional<double>> v;
    for (const json& x : p["tones_Hz"]) f.push_back(x.get<double>());
    for (const json& x : p["residual_db"]) v.push_back(x.is_number() ? std::optional<double>(x.get<double>()) : std::nullopt);
    if (f.size() != v.size()) return std::nullopt;
    m.freqs.push_back(f);
    m.values.push_back(v);
    m.rms.push_back(Number(p, "rms_error_db").value_or(NAN));
  }
  return m;
}

void DiagnosisSection(Page& page, const json& diag, const fs::path& file) {
  const json& stages = Need(diag, "stages", file, json::value_t::array);
  const json& rounds = Need(diag, "rounds", file, json::value_t::array);
  page.Section("diagnosis", "Diagnosis: which effect the model is missing",
               "Every candidate effect of the catalog was added to the model, fitted with the calibration's parameters and "
               "scored: ΔBIC (lower is better; the added parameters are penalised), the fall of the data residuals, whether "
               "the fitted effect is physical, and where the error falls (docs/diagnosis.md).");
  for (const json& r : rounds) {
    const int round = r.value("round", 0);
    const json* winner = nullptr;
    std::string html = fmt::format("<h3>Round {}</h3>\n<p class=\"verdict\">{}</p>\n", round, Escape(Text(r, "verdict")));
    if (r.contains("ambiguity") && r["ambiguity"].is_string()) html += "<p class=\"note\">" + Escape(r["ambiguity"].get<std::string>()) + "</p>\n";
    html += fmt::format("<table class=\"data candidates\" id=\"candidates-r{}\">\n<thead><tr><th>rank</th><th>effect</th>"
                        "<th>target</th><th>ΔBIC</th><th>residual fall (%)</th><th>plausible</th><th>fitted</th>"
                        "<th>finding</th></tr></thead>\n<tbody>\n",
                        round);
    const json& cands = Need(r, "candidates", file, json::value_t::array);
    for (const json& c : cands) {
      const bool is_winner = r.contains("winner") && r["winner"].is_number() && r["winner"] == c.value("rank", 0);
      if (is_winner) winner = &c;
      std::string values;
      if (c.contains("values")) {
        for (const json& v : c["values"]) values += (values.empty() ? "" : "; ") + Text(v, "path") + " " + Text(v, "text");
      }
      std::string finding = c.value("evaluated", false) ? Text(c, "sentence") : "not evaluated: " + Text(c, "failure");
      // what the sentence does not say already
      for (const char* key : {"implausible", "absorbed", "confirmation"}) {
        if (c.contains(key) && c[key].is_string() && finding.find(c[key].get<std::string>()) == std::string::npos) {
          finding += (std::string(key) == "implausible" ? "; not plausible: " : "; ") + c[key].get<std::string>();
        }
      }
      const std::optional<double> fall = Number(c, "cost_reduction");
      html += std::string("<tr") + (is_winner ? " class=\"winner\"" : "") + ">" + NumCell(Number(c, "rank"), "{:g}") +
              TextCell(Text(c, "effect")) + TextCell(Text(c, "target")) + NumCell(Number(c, "delta_bic"), "{:+.1f}") +
              NumCell(fall ? std::optional<double>(100 * *fall) : std::nullopt, "{:.1f}") +
              TextCell(c.value("plausible", false) ? "yes" : "no") + TextCell(values) + TextCell(finding, "sentence") + "</tr>\n";
    }
    html += "</tbody>\n</table>\n";
    page.Html(html);
    // where each candidate removes error: the stage's residual map, then each candidate's (a menu)
    if (round < 1 || static_cast<size_t>(round) > stages.size()) continue;
    const json& stage = stages[static_cast<size_t>(round - 1)];
    const std::optional<StageMap> before = stage.contains("fit") ? MapOf(stage["fit"]) : std::nullopt;
    if (!before) continue;
    json data = json::array({ResidualHeatmap(before->labels, before->freqs, before->values, "dB", "before (the stage)")});
    json buttons = json::array();
    std::vector<std::string> names = {"before: the calibrated stage"};
    json rms_data = json::array();
    json rx = json::array(), ry = json::array();
    for (size_t i = 0; i < before->labels.size(); ++i) {
      rx.push_back(before->labels[i]);
      ry.push_back(std::isfinite(before->rms[i]) ? json(before->rms[i]) : json(nullptr));
    }
    rms_data.push_back({{"type", "bar"}, {"name", "before"}, {"x", rx}, {"y", ry}, {"marker", {{"color", "#7f7f7f"}}}});
    int shown = 0;
    for (const json& c : cands) {
      if (!c.value("evaluated", false) || !c.contains("fit")) continue;
      const std::optional<StageMap> after = MapOf(c["fit"]);
      if (!after || after->labels.size() != before->labels.size()) continue;
      const std::string name = fmt::format("#{} {} on {}", c.value("rank", 0), Text(c, "effect"), Text(c, "target"));
      data.push_back(ResidualHeatmap(after->labels, after->freqs, after->values, "dB", name, false));
      names.push_back(name);
      if (shown < 3 || &c == winner) {  // the rms bars: the three best and the winner
        json y = json::array();
        for (double v : after->rms) y.push_back(std::isfinite(v) ? json(v) : json(nullptr));
        rms_data.push_back({{"type", "bar"}, {"name", name}, {"x", rx}, {"y", y}, {"marker", {{"color", Colour(static_cast<size_t>(shown))}}}});
        ++shown;
      }
    }
    for (size_t i = 0; i < names.size(); ++i) {
      json vis = json::array();
      for (size_t k = 0; k < names.size(); ++k) vis.push_back(k == i);
      buttons.push_back({{"label", names[i]}, {"method", "restyle"}, {"args", {{{"visible", vis}}}}});
    }
    json layout = {{"xaxis", Axis("frequency (Hz)")}, {"yaxis", {{"type", "category"}, {"automargin", true}}},
                   {"updatemenus", json::array({{{"buttons", buttons}, {"x", 1.0}, {"xanchor", "right"}, {"y", 1.25},
                                                 {"yanchor", "top"}, {"showactive", true}}})}};
    page.Figure(fmt::format("diagnosis-r{}-map", round),
                fmt::format("Round {}: residual (model − test, dB) before and with each candidate (menu)", round), data,
                layout, std::max(260, 110 + 40 * static_cast<int>(before->labels.size())));
    json bl = {{"barmode", "group"}, {"xaxis", {{"type", "category"}}}, {"yaxis", Axis("rms error (dB)")},
               {"legend", {{"orientation", "h"}, {"x", 0}, {"y", 1.2}}}};
    page.Figure(fmt::format("diagnosis-r{}-rms", round), fmt::format("Round {}: rms error per point, before and with the best candidates", round),
                rms_data, bl, 340);
  }
  page.EndSection();
}

void HistorySection(Page& page, const json& history, const fs::path& file) {
  const json& revs = Need(history, "revisions", file, json::value_t::array);
  if (revs.empty()) return;
  page.Section("history", "History: the error across model revisions",
               "Each revision is the model of one diagnosis round with the effect it added, refitted.");
  json x = json::array(), rms = json::array(), fn = json::array(), zeta = json::array(), labels = json::array();
  std::string t = "<table class=\"data\" id=\"history-table\">\n<thead><tr><th>revision</th><th>effect added</th><th>model"
                  "</th><th>rms (dB)</th><th>BIC</th><th>max |fn error| (%)</th><th>max |ζ error| (%)</th></tr></thead>\n"
                  "<tbody>\n";
  for (const json& r : revs) {
    const double rev = Number(r, "revision").value_or(static_cast<double>(x.size()));
    std::optional<double> fn_max, zeta_max;
    if (r.contains("points")) {
      for (const json& p : r["points"]) {
        if (auto v = Number(p, "fn_error_pct")) fn_max = std::max(fn_max.value_or(0), std::abs(*v));
        if (auto v = Number(p, "zeta_error_pct")) zeta_max = std::max(zeta_max.value_or(0), std::abs(*v));
      }
    }
    const std::string effect = r.contains("effect") && r["effect"].is_string() ? r["effect"].get<std::string>() : "(calibrated)";
    x.push_back(rev);
    labels.push_back(effect);
    rms.push_back(Number(r, "rms_error_db") ? json(*Number(r, "rms_error_db")) : json(nullptr));
    fn.push_back(fn_max ? json(*fn_max) : json(nullptr));
    zeta.push_back(zeta_max ? json(*zeta_max) : json(nullptr));
    t += "<tr data-revision=\"" + fmt::format("{:g}", rev) + "\">" + NumCell(rev, "{:g}") + TextCell(effect) +
         TextCell(fs::path(Text(r, "model")).filename().string()) + NumCell(Number(r, "rms_error_db"), "{:.4f}") +
         NumCell(Number(r, "bic"), "{:.1f}") + NumCell(fn_max, "{:.2f}") + NumCell(zeta_max, "{:.2f}") + "</tr>\n";
  }
  t += "</tbody>\n</table>\n";
  json data = json::array(
      {{{"type", "scatter"}, {"mode", "lines+markers"}, {"name", "rms error (dB)"}, {"x", x}, {"y", rms}, {"text", labels},
        {"marker", {{"size", 10}, {"color", "#1f77b4"}}}, {"hovertemplate", "revision %{x}: %{text}<br>rms %{y:.3f} dB<extra></extra>"}},
       {{"type", "scatter"}, {"mode", "lines+markers"}, {"name", "max |fn error| (%)"}, {"x", x}, {"y", fn}, {"yaxis", "y2"},
        {"marker", {{"color", "#2ca02c"}}}},
       {{"type", "scatter"}, {"mode", "lines+markers"}, {"name", "max |ζ error| (%)"}, {"x", x}, {"y", zeta}, {"yaxis", "y2"},
        {"marker", {{"color", "#ff7f0e"}}}}});
  json y2 = Axis("modal error (%)");
  y2["overlaying"] = "y";
  y2["side"] = "right";
  json xa = Axis("revision");
  xa["dtick"] = 1;
  json layout = {{"xaxis", xa}, {"yaxis", Axis("rms error (dB)")}, {"yaxis2", y2},
                 {"legend", {{"orientation", "h"}, {"x", 0}, {"y", 1.18}}}};
  page.Figure("history", "Error by revision", data, layout, 360);
  page.Html(t);
  page.EndSection();
}

void ProvenanceSection(Page& page, const json& manifest, const std::string& dir_label) {
  page.Section("provenance", "Provenance");
  std::string t = "<table class=\"kv\" id=\"provenance-table\">\n";
  const auto row = [&](const std::string& k, const std::string& v) { t += "<tr><th>" + Escape(k) + "</th>" + TextCell(v) + "</tr>\n"; };
  row("results folder", dir_label);
  row("written by", "ttfit " + Text(manifest, "command") + " (status: " + Text(manifest, "status") + ")");
  if (manifest.contains("provenance") && manifest["provenance"].is_object()) {
    const json& p = manifest["provenance"];
    row("ttfit version", Text(p, "ttfit_version"));
    row("git commit", Text(p, "git_commit"));
    row("command line", Text(p, "command_line"));
    row("date", Text(p, "date"));
    t += "</table>\n";
    if (p.contains("inputs") && p["inputs"].is_array() && !p["inputs"].empty()) {
      t += "<table class=\"data\" id=\"inputs-table\">\n<thead><tr><th>input file</th><th>SHA-256</th><th>bytes</th></tr>"
           "</thead>\n<tbody>\n";
      for (const json& in : p["inputs"]) {
        t += "<tr>" + TextCell(Text(in, "path")) + TextCell(Text(in, "sha256"), "hash") + NumCell(Number(in, "bytes"), "{:g}") + "</tr>\n";
      }
      t += "</tbody>\n</table>\n";
    }
  } else {
    row("provenance", "not recorded (the folder was written by an older ttfit)");
    t += "</table>\n";
  }
  page.Html(t);
  page.EndSection();
}

std::string FileName(const std::string& path) { return path.empty() ? "" : fs::path(path).filename().string(); }

// ---- batch --------------------------------------------------------------------------------

void BatchSections(Page& page, const json& b, const fs::path& file, const fs::path& dir) {
  const json& jobs = Need(b, "jobs", file, json::value_t::array);
  page.Section("jobs", "Jobs", "One calibration per hardware; each job's own report is linked (ttfit report writes them).");
  std::string t = "<table class=\"data\" id=\"jobs-table\">\n<thead><tr><th>hardware</th><th>status</th><th>rms (dB)</th>"
                  "<th>targets</th><th>time (s)</th><th>reason</th><th>report</th></tr></thead>\n<tbody>\n";
  json rx = json::array(), ry = json::array();
  for (const json& j : jobs) {
    const std::string id = Text(j, "id"), status = Text(j, "status");
    const bool ok = status == "done";
    const std::string targets = j.contains("targets_met") && j["targets_met"].is_boolean()
                                    ? (j["targets_met"].get<bool>() ? "met" : "missed")
                                    : "";
    const bool has_report = fs::is_regular_file(dir / "jobs" / id / "report.html");
    t += "<tr data-job=\"" + Escape(id) + "\">" + TextCell(id, "name") + TextCell(status, ok ? "pass" : "fail") +
         NumCell(Number(j, "rms_error_db"), "{:.4f}") + TextCell(targets, targets == "met" ? "pass" : (targets.empty() ? "" : "fail")) +
         NumCell(Number(j, "seconds"), "{:.1f}") + TextCell(Text(j, "reason"), "sentence") +
         (has_report ? "<td><a href=\"jobs/" + Escape(id) + "/report.html\">report</a></td>" : "<td class=\"na\">&ndash;</td>") +
         "</tr>\n";
    rx.push_back(id);
    ry.push_back(Number(j, "rms_error_db") ? json(*Number(j, "rms_error_db")) : json(nullptr));
  }
  t += "</tbody>\n</table>\n";
  page.Html(t);
  page.Figure("batch-rms", "rms error per hardware (dB)",
              json::array({{{"type", "bar"}, {"x", rx}, {"y", ry}, {"marker", {{"color", "#1f77b4"}}}, {"name", "rms"}}}),
              {{"xaxis", {{"type", "category"}}}, {"yaxis", Axis("rms error (dB)")}}, 320);
  page.EndSection();

  // parameters across the hardware: one row per parameter, one column per job
  const json& params = Need(b, "parameters", file, json::value_t::array);
  page.Section("parameters", "Parameters across the hardware",
               "Fitted values in each CALIB's units with their standard errors; flags as the fits give them.");
  std::string pt = "<table class=\"data\" id=\"batch-parameter-table\">\n<thead><tr><th>parameter</th><th>unit</th>";
  for (const json& j : jobs) pt += "<th>" + Escape(Text(j, "id")) + "</th>";
  pt += "</tr></thead>\n<tbody>\n";
  for (const json& p : params) {
    pt += "<tr data-parameter=\"" + Escape(Text(p, "name")) + "\">" + TextCell(Text(p, "name"), "name") + TextCell(Text(p, "unit"));
    const json& values = p.contains("values") ? p["values"] : json::object();
    for (const json& j : jobs) {
      const std::string id = Text(j, "id");
      if (!values.contains(id)) {
        pt += "<td class=\"na\"></td>";
        continue;
      }
      const json& v = values[id];
      const auto value = Number(v, "value"), se = Number(v, "std_error");
      std::string flags;
      if (v.contains("flags")) {
        for (const json& f : v["flags"]) flags += (flags.empty() ? "" : ", ") + f.get<std::string>();
      }
      pt += value ? fmt::format("<td class=\"num{}\" data-value=\"{}\"{}>{:.4g}{}{}</td>", flags.empty() ? "" : " flag", *value,
                                se ? fmt::format(" data-std-error=\"{}\"", *se) : "", *value,
                                se ? fmt::format(" ± {:.2g}", *se) : "", flags.empty() ? "" : " (" + Escape(flags) + ")")
                  : "<td class=\"na\">&ndash;</td>";
    }
    pt += "</tr>\n";
  }
  pt += "</tbody>\n</table>\n";
  page.Html(pt);
  // each fitted speed table across the hardware
  if (b.contains("tables") && b["tables"].is_array()) {
    for (const json& tb : b["tables"]) {
      const std::string prefix = Text(tb, "prefix"), unit = Text(tb, "unit");
      const json& values = Need(tb, "values", file, json::value_t::object);
      const json& speeds = Need(tb, "speeds_rpm", file, json::value_t::array);
      json data = json::array();
      size_t k = 0;
      for (const auto& [id, vals] : values.items()) {
        if (!vals.is_array()) continue;
        json x = json::array(), y = json::array(), e = json::array();
        for (size_t i = 0; i < vals.size() && i < speeds.size(); ++i) {
          if (!vals[i].is_object() || !Number(vals[i], "value")) continue;
          x.push_back(speeds[i]);
          y.push_back(*Number(vals[i], "value"));
          e.push_back(Number(vals[i], "std_error").value_or(0));
        }
        data.push_back({{"type", "scatter"}, {"mode", "lines+markers"}, {"name", id}, {"x", x}, {"y", y},
                        {"error_y", {{"type", "data"}, {"array", e}}}, {"marker", {{"color", Colour(k)}, {"size", 8}}},
                        {"line", {{"color", Colour(k)}}}});
        ++k;
      }
      page.Figure("batch-table-" + prefix, prefix + " across the hardware (±1 std error)", data,
                  {{"xaxis", Axis("speed (rpm)")}, {"yaxis", Axis(prefix + (unit.empty() ? "" : " (" + unit + ")"))}}, 340);
    }
  }
  page.EndSection();

  // modal errors across the hardware
  if (b.contains("modal") && b["modal"].is_array() && !b["modal"].empty()) {
    page.Section("modal", "Modal errors across the hardware");
    std::string mt = "<table class=\"data\" id=\"batch-modal-table\">\n<thead><tr><th>hardware</th><th>point</th><th>fn test "
                     "(Hz)</th><th>fn model (Hz)</th><th>fn error (%)</th><th>ζ test</th><th>ζ model</th><th>ζ error (%)</th>"
                     "</tr></thead>\n<tbody>\n";
    std::map<std::string, std::pair<json, json>> err;  // hardware -> (speeds, fn errors, ...)
    json data = json::array();
    std::vector<std::string> order;
    for (const json& m : b["modal"]) {
      mt += "<tr data-job=\"" + Escape(Text(m, "hardware")) + "\">" + TextCell(Text(m, "hardware")) + TextCell(Text(m, "point")) +
            NumCell(Number(m, "fn_test_Hz"), "{:.3f}") + NumCell(Number(m, "fn_model_Hz"), "{:.3f}") +
            NumCell(Number(m, "fn_error_pct"), "{:+.2f}") + NumCell(Number(m, "zeta_test"), "{:.4f}") +
            NumCell(Number(m, "zeta_model"), "{:.4f}") + NumCell(Number(m, "zeta_error_pct"), "{:+.2f}") + "</tr>\n";
      const std::string id = Text(m, "hardware");
      if (!err.count(id)) order.push_back(id);
      auto& [xs, ys] = err[id];
      if (auto z = Number(m, "zeta_error_pct")) {
        xs.push_back(Number(m, "speed_rpm").value_or(0));
        ys.push_back(*z);
      }
    }
    mt += "</tbody>\n</table>\n";
    page.Html(mt);
    for (size_t k = 0; k < order.size(); ++k) {
      data.push_back({{"type", "scatter"}, {"mode", "lines+markers"}, {"name", order[k]}, {"x", err[order[k]].first},
                      {"y", err[order[k]].second}, {"marker", {{"color", Colour(k)}, {"size", 8}}}});
    }
    page.Figure("batch-zeta-errors", "ζ error against speed per hardware (%)", data,
                {{"xaxis", Axis("speed (rpm)")}, {"yaxis", Axis("ζ model − test (%)")}}, 340);
    page.EndSection();
  }
  std::string diag;
  for (const json& j : jobs) {
    if (j.contains("diagnosis") && j["diagnosis"].is_object()) {
      diag += "<li><b>" + Escape(Text(j, "id")) + "</b>: " + Escape(Text(j["diagnosis"], "verdict")) + "</li>\n";
    }
  }
  if (!diag.empty()) {
    page.Section("diagnosis", "Diagnosis of the jobs that miss their targets");
    page.Html("<ul class=\"findings\">\n" + diag + "</ul>\n");
    page.EndSection();
  }
}

}  // namespace

namespace {
std::string BuildReportUnchecked(const std::string& dir_text, const ReportOptions& options);
}  // namespace

std::string BuildReport(const std::string& dir_text, const ReportOptions& options) {
  try {
    return BuildReportUnchecked(dir_text, options);
  } catch (const json::exception& e) {
    // a result file of the right shape at the top but not below (edited, or another tool's)
    throw std::invalid_argument(fmt::format("{}: a result file holds a value of the wrong type: {}", dir_text, e.what()));
  }
}

namespace {

// ---- tune: the TTFRF before and after, the design, robustness, the virtual-test confirmation -----

std::vector<double> Doubles(const json& j) {
  std::vector<double> v;
  if (!j.is_array()) return v;
  for (const json& x : j) v.push_back(x.is_number() ? x.get<double>() : std::nan(""));
  return v;
}

void TuneSections(Page& page, const json& tj, const fs::path& file) {
  const json& points = Need(tj, "points", file, json::value_t::array);
  const json& ob = Need(tj, "objective", file, json::value_t::object);
  const std::string kind = Text(ob, "kind");
  std::vector<double> band = ob.contains("band_Hz") ? Doubles(ob["band_Hz"]) : std::vector<double>{};
  page.Section("ttfrf", "TTFRF before and after tuning",
               Escape(fmt::format("The model's TTFRF at every operating point with the initial design (dashed) and the tuned "
                                  "design (solid); {} objective {:.3f} dB → {:.3f} dB.",
                                  kind == "peak" ? "largest peak in the shaded band: the" : kind == "rms" ? "rms over the shaded band: the"
                                                                                                            : "magnitude at the orders (dotted): the",
                                  Number(tj, "initial_db").value_or(NAN), Number(tj, "tuned_db").value_or(NAN))));
  json data = json::array();
  json shapes = json::array();
  for (size_t i = 0; i < points.size(); ++i) {
    const json& p = points[i];
    if (!p.contains("ttfrf")) continue;
    const json& tf = p["ttfrf"];
    const std::string label = Text(p, "label");
    data.push_back({{"type", "scatter"}, {"mode", "lines"}, {"name", label + " initial"}, {"x", tf["frequency_Hz"]},
                    {"y", tf["initial_db"]}, {"line", {{"color", Colour(i)}, {"width", 1.5}, {"dash", "dash"}}},
                    {"legendgroup", label}});
    data.push_back({{"type", "scatter"}, {"mode", "lines"}, {"name", label + " tuned"}, {"x", tf["frequency_Hz"]},
                    {"y", tf["tuned_db"]}, {"line", {{"color", Colour(i)}, {"width", 2.2}}}, {"legendgroup", label}});
    if (kind == "orders" && p.contains("tuned_peaks")) {
      for (const json& pk : p["tuned_peaks"]) {
        if (const auto f = Number(pk, "frequency_Hz")) shapes.push_back(VerticalLine(*f, Colour(i), "dot"));
      }
    }
  }
  if (band.size() == 2) {
    shapes.push_back({{"type", "rect"}, {"xref", "x"}, {"yref", "paper"}, {"x0", band[0]}, {"x1", band[1]}, {"y0", 0}, {"y1", 1},
                      {"fillcolor", "rgba(31,119,180,0.07)"}, {"line", {{"width", 0}}}, {"layer", "below"}});
  }
  json layout = {{"xaxis", Axis("frequency (Hz)")}, {"yaxis", Axis("|TTFRF| (dB)")}, {"shapes", shapes}};
  page.Figure("tune-ttfrf", "TTFRF: initial (dashed) and tuned (solid)", data, layout, 460);
  std::string t = "<table class=\"data\" id=\"tune-points\">\n<thead><tr><th>point</th><th>speed (rpm)</th><th>mean torque "
                  "(Nm)</th><th>amplitude (Nm)</th><th>initial (dB)</th><th>tuned (dB)</th><th>at (Hz)</th></tr></thead>\n<tbody>\n";
  for (const json& p : points) {
    t += "<tr data-point=\"" + Escape(Text(p, "label")) + "\">" + TextCell(Text(p, "label"), "name") +
         NumCell(Number(p, "speed_rpm"), "{:g}") + NumCell(Number(p, "mean_torque_Nm"), "{:g}") +
         NumCell(Number(p, "amplitude_Nm"), "{:g}") + NumCell(Number(p, "initial_db"), "{:.3f}") +
         NumCell(Number(p, "tuned_db"), "{:.3f}") + NumCell(Number(p, "tuned_frequency_Hz"), "{:.3f}") + "</tr>\n";
  }
  page.Html(t + "</tbody>\n</table>\n");
  page.EndSection();

  page.Section("design", "Tuned design",
               "In the TUNE file's units. <b>at bound</b>: the value sits on a bound, so the target may improve beyond it.");
  t = "<table class=\"data\" id=\"tune-parameters\">\n<thead><tr><th>parameter</th><th>initial</th><th>tuned</th><th>unit</th>"
      "<th>lower</th><th>upper</th><th>tolerance</th><th>flags</th></tr></thead>\n<tbody>\n";
  for (const json& p : Need(tj, "parameters", file, json::value_t::array)) {
    const bool at = p.value("at_bound", false);
    t += "<tr data-parameter=\"" + Escape(Text(p, "path")) + "\">" + TextCell(Text(p, "path"), "name") +
         NumCell(Number(p, "initial"), "{:.6g}") + NumCell(Number(p, "tuned"), "{:.6g}") + TextCell(Text(p, "unit")) +
         NumCell(Number(p, "lower"), "{:.6g}") + NumCell(Number(p, "upper"), "{:.6g}") + TextCell(Text(p, "tolerance")) +
         TextCell(at ? "at bound" : "", at ? "flag" : "") + "</tr>\n";
  }
  page.Html(t + "</tbody>\n</table>\n");
  if (tj.contains("constraints") && tj["constraints"].is_array() && !tj["constraints"].empty()) {
    std::string c = "<table class=\"data\" id=\"tune-constraints\">\n<thead><tr><th>constraint</th><th>initial</th>"
                    "<th>tuned</th><th>holds</th></tr></thead>\n<tbody>\n";
    for (const json& k : tj["constraints"]) {
      const bool holds = k.value("holds", false);
      c += "<tr>" + TextCell(Text(k, "constraint")) + NumCell(Number(k, "initial_value")) + NumCell(Number(k, "tuned_value")) +
           TextCell(holds ? "yes" : "no", holds ? "pass" : "fail") + "</tr>\n";
    }
    page.Html(c + "</tbody>\n</table>\n");
  }
  page.EndSection();

  if (tj.contains("robustness") && tj["robustness"].is_array() && !tj["robustness"].empty()) {
    page.Section("robustness", "Robustness to tolerances",
                 "How much the objective rises when each tuned value is off by its tolerance (the others tuned), and at the "
                 "worst corner of the tolerance box: what manufacturing can cost.");
    json x = json::array(), y = json::array();
    std::string r = "<table class=\"data\" id=\"tune-robustness\">\n<thead><tr><th>parameter</th><th>low (dB)</th>"
                    "<th>high (dB)</th><th>worst change (dB)</th><th>constraints hold</th></tr></thead>\n<tbody>\n";
    for (const json& row : tj["robustness"]) {
      x.push_back(Text(row, "parameter"));
      y.push_back(row.contains("worst_change_db") ? row["worst_change_db"] : json(nullptr));
      const bool holds = row.value("constraints_hold", false);
      r += "<tr data-parameter=\"" + Escape(Text(row, "parameter")) + "\">" + TextCell(Text(row, "parameter"), "name") +
           NumCell(Number(row, "objective_low_db"), "{:.3f}") + NumCell(Number(row, "objective_high_db"), "{:.3f}") +
           NumCell(Number(row, "worst_change_db"), "{:+.3f}") + TextCell(holds ? "yes" : "no", holds ? "pass" : "fail") + "</tr>\n";
    }
    json bars = json::array({{{"type", "bar"}, {"x", x}, {"y", y}, {"marker", {{"color", "#d62728"}}}, {"name", "worst change"},
                              {"hovertemplate", "%{x}: %{y:+.3f} dB<extra></extra>"}}});
    page.Figure("tune-robustness", "Worst objective change within the tolerances (dB)", bars,
                {{"xaxis", {{"automargin", true}}}, {"yaxis", Axis("dB")}}, 320);
    page.Html(r + "</tbody>\n</table>\n");
    page.EndSection();
  }

  if (tj.contains("confirmation") && tj["confirmation"].is_object()) {
    const json& cf = tj["confirmation"];
    page.Section("confirmation", "Confirmation in the virtual test",
                 Escape(fmt::format("Both designs measured in the virtual test of {} (CVODE and the lab's processing), the "
                                    "objective over the plan's tones, beside the linear model on the same tones: {:.3f} dB → "
                                    "{:.3f} dB measured, {:.3f} dB → {:.3f} dB linear.",
                                    FileName(Text(cf, "plan")), Number(cf, "test_initial_db").value_or(NAN),
                                    Number(cf, "test_tuned_db").value_or(NAN), Number(cf, "linear_initial_db").value_or(NAN),
                                    Number(cf, "linear_tuned_db").value_or(NAN))));
    json labels = json::array();
    json li = json::array(), lt = json::array(), ti = json::array(), tt = json::array();
    std::string c = "<table class=\"data\" id=\"tune-confirmation\">\n<thead><tr><th>point</th><th>linear initial (dB)</th>"
                    "<th>linear tuned (dB)</th><th>test initial (dB)</th><th>test tuned (dB)</th></tr></thead>\n<tbody>\n";
    for (const json& p : Need(cf, "points", file, json::value_t::array)) {
      labels.push_back(Text(p, "label"));
      li.push_back(p["linear_initial_db"]);
      lt.push_back(p["linear_tuned_db"]);
      ti.push_back(p["test_initial_db"]);
      tt.push_back(p["test_tuned_db"]);
      c += "<tr data-point=\"" + Escape(Text(p, "label")) + "\">" + TextCell(Text(p, "label"), "name") +
           NumCell(Number(p, "linear_initial_db"), "{:.3f}") + NumCell(Number(p, "linear_tuned_db"), "{:.3f}") +
           NumCell(Number(p, "test_initial_db"), "{:.3f}") + NumCell(Number(p, "test_tuned_db"), "{:.3f}") + "</tr>\n";
    }
    json bars = json::array({{{"type", "bar"}, {"name", "virtual test, initial"}, {"x", labels}, {"y", ti}, {"marker", {{"color", "#aec7e8"}}}},
                             {{"type", "bar"}, {"name", "virtual test, tuned"}, {"x", labels}, {"y", tt}, {"marker", {{"color", "#1f77b4"}}}},
                             {{"type", "scatter"}, {"mode", "markers"}, {"name", "linear, initial"}, {"x", labels}, {"y", li},
                              {"marker", {{"color", "#7f7f7f"}, {"symbol", "circle-open"}, {"size", 10}}}},
                             {{"type", "scatter"}, {"mode", "markers"}, {"name", "linear, tuned"}, {"x", labels}, {"y", lt},
                              {"marker", {{"color", "#000000"}, {"symbol", "x"}, {"size", 9}}}}});
    page.Figure("tune-confirmation", "Objective per point: virtual test (bars) and linear model (markers)", bars,
                {{"barmode", "group"}, {"xaxis", {{"automargin", true}}}, {"yaxis", Axis("dB")}}, 360);
    page.Html(c + "</tbody>\n</table>\n");
    page.EndSection();
  }

  if (tj.contains("solver") && tj["solver"].is_object()) {
    const json& sv = tj["solver"];
    page.Section("solver", "Solver");
    std::string t2 = "<table class=\"data\" id=\"tune-starts\">\n<thead><tr><th>start</th><th>origin</th><th>start (dB)</th>"
                     "<th>end (dB)</th><th>evaluations</th><th>result</th></tr></thead>\n<tbody>\n";
    int k = 0;
    for (const json& st : Need(sv, "starts", file, json::value_t::array)) {
      ++k;
      const bool best = Number(sv, "best_start").value_or(0) == k;
      t2 += "<tr>" + TextCell(fmt::format("{}{}", k, best ? " (best)" : "")) + TextCell(Text(st, "origin")) +
            NumCell(Number(st, "start_db"), "{:.4f}") + NumCell(Number(st, "end_db"), "{:.4f}") +
            NumCell(Number(st, "evaluations"), "{:g}") + TextCell(Text(st, "result")) + "</tr>\n";
    }
    t2 += "</tbody>\n</table>\n";
    t2 += fmt::format("<p class=\"note\">global search: {}{}; local: {}; {} evaluations in {:.2f} s.</p>\n", Escape(Text(sv, "global")),
                      Text(sv, "global_result").empty() ? "" : " (" + Escape(Text(sv, "global_result")) + ")", Escape(Text(sv, "local")),
                      Number(sv, "evaluations").value_or(0), Number(sv, "seconds").value_or(0));
    page.Html(t2);
    page.EndSection();
  }
}

// The compare.json of each build of a joint calibration (DIR/builds/NAME/compare.json, in the
// order given), their points and modal rows with ids "NAME/point".
struct JointCompares {
  std::vector<Point> points;
  std::vector<ModalRow> rows;
  std::string calib;  // the CALIB the comparisons name
  std::optional<double> fn_target, zeta_target;  // the CALIB's targets (the first build's compare.json)
};

JointCompares ReadJointCompares(const fs::path& dir, const std::vector<std::string>& names) {
  JointCompares j;
  for (const std::string& name : names) {
    const fs::path f = dir / "builds" / name / "compare.json";
    const std::optional<json> cj = ReadJson(f, false);
    if (!cj) continue;
    if (j.calib.empty()) {
      j.calib = Text(*cj, "calib");
      if (cj->contains("targets")) {
        j.fn_target = Number((*cj)["targets"], "fn_pct");
        j.zeta_target = Number((*cj)["targets"], "zeta_pct");
      }
    }
    for (Point p : ComparePoints(*cj, f)) {
      p.id = name + "/" + p.id;
      j.points.push_back(std::move(p));
    }
    for (ModalRow r : ModalFromCompare(*cj, f)) {
      r.id = name + "/" + r.id;
      j.rows.push_back(std::move(r));
    }
  }
  return j;
}

std::string BuildReportUnchecked(const std::string& dir_text, const ReportOptions& options) {
  if (ChartLibrary().empty()) {
    throw std::runtime_error("this ttfit was built without the charting library (third_party/plotly: run scripts/setup, "
                             "which installs it with npm, then rebuild)");
  }
  const fs::path dir(dir_text);
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw std::invalid_argument(dir_text + ": not a folder");
  const fs::path manifest_file = dir / "manifest.json";
  const std::optional<json> manifest = ReadJson(manifest_file, false);
  if (!manifest) {
    throw std::invalid_argument(manifest_file.string() + ": missing: not a ttfit output folder (ttfit fit, compare, batch, "
                                "diagnose or tune --out DIR writes one)");
  }
  if (Text(*manifest, "format") != "ttfit-output") {
    throw std::invalid_argument(manifest_file.string() + ": key 'format' is not \"ttfit-output\"");
  }
  const std::string command = Text(*manifest, "command");
  const std::string label = options.source_label.empty() ? dir_text : options.source_label;
  Page page;
  std::string title, subtitle;
  if (command == "fit") {
    const fs::path fit_file = dir / "fit.json";
    const json fit = *ReadJson(fit_file, true);
    const fs::path compare_file = dir / "compare.json";
    const std::optional<json> compare = ReadJson(compare_file, false);
    title = "ttfit fit: " + (compare ? FileName(Text(*compare, "calib")) : fs::path(label).filename().string());
    subtitle = compare ? Escape(fmt::format("model {}, dataset {}, {} mode", FileName(Text(*compare, "model")),
                                            FileName(Text(*compare, "dataset")), Text(fit, "mode")))
                       : Escape(Text(fit, "mode") + " mode");
    // A joint calibration across builds: each build's compare.json in builds/NAME/, its points
    // drawn as "NAME/point" (the ids of fit.json)
    std::vector<Point> joint_points;
    std::vector<ModalRow> joint_rows;
    if (!compare && fit.contains("builds") && fit["builds"].is_array()) {
      std::vector<std::string> build_names;
      for (const auto& b : fit["builds"]) build_names.push_back(Text(b, "name"));
      const JointCompares j = ReadJointCompares(dir, build_names);
      joint_points = j.points;
      joint_rows = j.rows;
      if (!j.calib.empty()) title = "ttfit fit: " + FileName(j.calib);
      subtitle = Escape(fmt::format("joint calibration of {} builds ({}), {} mode", build_names.size(),
                                    fmt::join(build_names, ", "), Text(fit, "mode")));
    }
    if (compare || !joint_points.empty()) {
      const std::vector<Point> points = compare ? ComparePoints(*compare, compare_file) : joint_points;
      OverlaySection(page, points,
                     std::string(compare ? "" : "Every build's fitted model against its own measurements (points "
                                                "named build/point). ") +
                         "The fitted model against the measured TTFRF at every fitted tone (test: dots with ±1 standard "
                         "deviation from the coherence; model: lines; dotted / dashed lines: the tracked mode of test / model).");
      ResidualMapSection(page, points);
    } else {
      page.Html("<p class=\"note\">No compare.json in this folder (written by an older ttfit fit): no test-against-model "
                "charts. Run the fit again, or ttfit compare CALIB --model fitted_model.yaml --out DIR.</p>\n");
    }
    std::optional<double> fn_t, zeta_t;
    if (fit.contains("targets")) {
      fn_t = Number(fit["targets"], "fn_pct");
      zeta_t = Number(fit["targets"], "zeta_pct");
    }
    std::vector<ModalRow> rows = ModalFromFit(fit, fit_file);
    if (compare || !joint_rows.empty()) {  // the standard errors of the errors come from compare
      const std::vector<ModalRow> c = compare ? ModalFromCompare(*compare, compare_file) : joint_rows;
      for (size_t i = 0; i < rows.size() && i < c.size(); ++i) {
        if (rows[i].id == c[i].id) rows[i].fn_err_se = c[i].fn_err_se, rows[i].zeta_err_se = c[i].zeta_err_se;
      }
    }
    ModalSection(page, rows, fn_t, zeta_t);
    ParameterSection(page, fit, fit_file);
    FitSummarySection(page, fit);
    if (compare) FindingsSection(page, *compare);
  } else if (command == "compare" && !fs::exists(dir / "compare.json") && fs::is_directory(dir / "builds")) {
    // `ttfit compare` of a joint CALIB: builds/NAME/compare.json, the builds in name order
    std::vector<std::string> build_names;
    for (const auto& e : fs::directory_iterator(dir / "builds")) {
      if (fs::exists(e.path() / "compare.json")) build_names.push_back(e.path().filename().string());
    }
    std::sort(build_names.begin(), build_names.end());
    const JointCompares j = ReadJointCompares(dir, build_names);
    title = "ttfit compare: " + FileName(j.calib);
    subtitle = Escape(fmt::format("joint calibration of {} builds ({})", build_names.size(), fmt::join(build_names, ", ")));
    OverlaySection(page, j.points,
                   "Every build's model against its own measurements (points named build/point), at the CALIB's start "
                   "values (test: dots with ±1 standard deviation from the coherence; model: lines; dotted / dashed "
                   "lines: the tracked mode of test / model).");
    ResidualMapSection(page, j.points);
    ModalSection(page, j.rows, j.fn_target, j.zeta_target);
  } else if (command == "compare") {
    const fs::path compare_file = dir / "compare.json";
    const json compare = *ReadJson(compare_file, true);
    title = "ttfit compare: " + FileName(Text(compare, "model"));
    subtitle = Escape(fmt::format("against {}{}, {} mode", FileName(Text(compare, "dataset")),
                                  Text(compare, "calib").empty() ? "" : " (" + FileName(Text(compare, "calib")) + ")",
                                  Text(compare, "mode")));
    const std::vector<Point> points = ComparePoints(compare, compare_file);
    OverlaySection(page, points,
                   "The model against the measured TTFRF at every tone (test: dots with ±1 standard deviation from the "
                   "coherence; model: lines; dotted / dashed lines: the tracked mode of test / model).");
    ResidualMapSection(page, points);
    std::optional<double> fn_t, zeta_t;
    if (compare.contains("targets")) {
      fn_t = Number(compare["targets"], "fn_pct");
      zeta_t = Number(compare["targets"], "zeta_pct");
    }
    ModalSection(page, ModalFromCompare(compare, compare_file), fn_t, zeta_t);
    FindingsSection(page, compare);
  } else if (command == "diagnose") {
    const fs::path diag_file = dir / "diagnosis.json";
    const json diag = *ReadJson(diag_file, true);
    const fs::path history_file = dir / "history.json";
    const std::optional<json> history = ReadJson(history_file, false);
    const json& stages = Need(diag, "stages", diag_file, json::value_t::array);
    title = "ttfit diagnose: " + (stages.empty() ? label : FileName(Text(stages[0], "calib")));
    const size_t rounds = Need(diag, "rounds", diag_file, json::value_t::array).size();
    subtitle = Escape(fmt::format("{} round{}", rounds, rounds == 1 ? "" : "s"));
    if (history) HistorySection(page, *history, history_file);
    DiagnosisSection(page, diag, diag_file);
  } else if (command == "batch") {
    const fs::path batch_file = dir / "batch.json";
    const json b = *ReadJson(batch_file, true);
    title = "ttfit batch: " + Text(b, "name");
    const size_t njobs = Need(b, "jobs", batch_file, json::value_t::array).size();
    subtitle = Escape(fmt::format("{} jobs, {} failed", njobs, Number(b, "failures").value_or(0)));
    BatchSections(page, b, batch_file, dir);
  } else if (command == "tune") {
    const fs::path tune_file = dir / "tune.json";
    const json tj = *ReadJson(tune_file, true);
    title = "ttfit tune: " + FileName(Text(tj, "tune"));
    subtitle = Escape(fmt::format("model {}, {} objective", FileName(Text(tj, "model")),
                                  tj.contains("objective") ? Text(tj["objective"], "kind") : std::string("?")));
    TuneSections(page, tj, tune_file);
  } else {
    throw std::invalid_argument(fmt::format("{}: key 'command' is \"{}\": ttfit report draws fit, compare, diagnose, batch and tune folders",
                                            manifest_file.string(), command));
  }
  ProvenanceSection(page, *manifest, label);
  if (page.figures() == 0) throw std::invalid_argument(dir_text + ": nothing to draw (no points in its results)");
  const std::string date = options.date.empty() ? UtcNow() : options.date;
  return page.Render(title, subtitle + " &middot; " + Escape(label),
                     fmt::format("Report made {} by ttfit {} (git {}) with {}.", date, TtfitVersion(), TtfitGitCommit(),
                                 ChartLibraryName()));
}

}  // namespace

size_t FigureCount(const std::string& html) {
  size_t n = 0;
  const std::string key = "\" data-figure=\"";
  for (size_t p = html.find(key); p != std::string::npos; p = html.find(key, p + 1)) ++n;
  return n;
}

std::vector<std::pair<std::string, std::string>> ExtractSvgs(const std::string& dom) {
  const auto attr = [&](size_t from, size_t to, const std::string& name) -> std::string {
    const std::string key = name + "=\"";
    const size_t a = dom.find(key, from);
    if (a == std::string::npos || a > to) return {};
    const size_t b = dom.find('"', a + key.size());
    return b == std::string::npos ? std::string() : dom.substr(a + key.size(), b - a - key.size());
  };
  const auto unescape_html = [](std::string s) {
    const std::pair<const char*, const char*> ents[] = {{"&quot;", "\""}, {"&lt;", "<"}, {"&gt;", ">"}, {"&#39;", "'"}, {"&amp;", "&"}};
    for (const auto& [e, c] : ents) {
      for (size_t p = s.find(e); p != std::string::npos; p = s.find(e, p + 1)) s.replace(p, std::string(e).size(), c);
    }
    return s;
  };
  const size_t body = dom.find("<body");
  if (body != std::string::npos) {
    const size_t end = dom.find('>', body);
    const std::string errors = unescape_html(attr(body, end, "data-ttfit-errors"));
    if (!errors.empty() && errors != "[]") throw std::runtime_error("the report page reported errors: " + errors);
  }
  std::vector<std::pair<std::string, std::string>> out;
  const std::string tag = "<div class=\"ttfit-svg\"";
  for (size_t p = dom.find(tag); p != std::string::npos; p = dom.find(tag, p + 1)) {
    const size_t end = dom.find('>', p);
    const std::string id = unescape_html(attr(p, end, "data-figure"));
    std::string url = unescape_html(attr(p, end, "data-url"));
    const std::string prefix = "data:image/svg+xml,";
    if (id.empty() || url.compare(0, prefix.size(), prefix) != 0) continue;
    out.emplace_back(id, PercentDecode(url.substr(prefix.size())));
  }
  return out;
}

}  // namespace ttfit::report
