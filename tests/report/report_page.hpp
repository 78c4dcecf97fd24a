// For the report tests: read a report page back (its embedded figures, its tables' numbers)
// and the attributes its self-check sets on <body> in a browser's dumped DOM, and check them
// against the result files they came from.
#pragma once

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>

#include <cmath>
#include <regex>
#include <string>
#include <utility>
#include <vector>

namespace ttfit::testing::report_page {

using nlohmann::json;

inline std::string Unescape(std::string s) {
  const std::pair<std::string, std::string> ents[] = {{"&quot;", "\""}, {"&lt;", "<"}, {"&gt;", ">"}, {"&#39;", "'"},
                                                      {"&amp;", "&"}};
  for (const auto& [e, c] : ents) {
    for (size_t p = s.find(e); p != std::string::npos; p = s.find(e, p + c.size())) s.replace(p, e.size(), c);
  }
  return s;
}

// An attribute of the <body> element of a dumped DOM ("" when absent).
inline std::string BodyAttr(const std::string& dom, const std::string& name) {
  const size_t b = dom.find("<body");
  if (b == std::string::npos) return "";
  const size_t end = dom.find('>', b);
  const std::string key = name + "=\"";
  const size_t a = dom.find(key, b);
  if (a == std::string::npos || a > end) return "";
  return Unescape(dom.substr(a + key.size(), dom.find('"', a + key.size()) - a - key.size()));
}

// The embedded figures (the JSON the page draws).
inline json Figures(const std::string& html) {
  const std::string open = "<script type=\"application/json\" id=\"ttfit-figures\">";
  const size_t a = html.find(open);
  if (a == std::string::npos) return json::array();
  const size_t b = html.find("</script>", a);
  return json::parse(html.substr(a + open.size(), b - a - open.size()));
}

// The cells of the rows `<tr data-KEY="NAME">` of a table: NAME -> each cell's data-value (NaN
// for a cell without a number).
inline std::vector<std::pair<std::string, std::vector<double>>> Rows(const std::string& html, const std::string& table_id,
                                                             const std::string& key) {
  std::vector<std::pair<std::string, std::vector<double>>> rows;
  const size_t t0 = html.find("id=\"" + table_id + "\"");
  if (t0 == std::string::npos) return rows;
  const size_t t1 = html.find("</table>", t0);
  const std::string table = html.substr(t0, t1 - t0);
  const std::regex row("<tr data-" + key + "=\"([^\"]*)\">(.*?)</tr>");
  const std::regex cell("<td([^>]*)>");
  const std::regex value("data-value=\"([^\"]*)\"");
  for (std::sregex_iterator it(table.begin(), table.end(), row), end; it != end; ++it) {
    std::vector<double> cells;
    const std::string inner = (*it)[2];
    for (std::sregex_iterator c(inner.begin(), inner.end(), cell); c != end; ++c) {
      const std::string attrs = (*c)[1];
      std::smatch m;
      cells.push_back(std::regex_search(attrs, m, value) ? std::stod(m[1]) : NAN);
    }
    rows.emplace_back(Unescape((*it)[1]), cells);
  }
  return rows;
}


inline double Or(const json& v) { return v.is_number() ? v.get<double>() : NAN; }

// A number the page holds (data-value) against the file's: the full value, exactly.
inline void ExpectSame(double shown, double file, const std::string& what) {
  if (std::isnan(file)) {
    EXPECT_TRUE(std::isnan(shown)) << what;
  } else {
    EXPECT_EQ(shown, file) << what;
  }
}

// The report's parameter and modal tables hold fit.json's every parameter (value, std error,
// bounds, initial) and every point (speed, fn, zeta, errors, rms) exactly.
inline void ExpectTablesHoldFitJson(const std::string& html, const json& fit) {
  const auto params = Rows(html, "parameter-table", "parameter");
  ASSERT_EQ(params.size(), fit["parameters"].size());
  for (const auto& [name, cells] : params) {
    ASSERT_TRUE(fit["parameters"].contains(name)) << name;
    const json& p = fit["parameters"][name];
    ASSERT_EQ(cells.size(), 8u) << name;  // name, value, std error, unit, lower, upper, initial, flags
    ExpectSame(cells[1], Or(p["value"]), name + " value");
    ExpectSame(cells[2], Or(p["std_error"]), name + " std_error");
    ExpectSame(cells[4], Or(p["lower"]), name + " lower");
    ExpectSame(cells[5], Or(p["upper"]), name + " upper");
    ExpectSame(cells[6], Or(p["initial"]), name + " initial");
  }
  const auto modal = Rows(html, "modal-table", "point");
  ASSERT_EQ(modal.size(), fit["modal"].size());
  for (size_t i = 0; i < modal.size(); ++i) {
    const json& m = fit["modal"][i];
    const auto& cells = modal[i].second;
    EXPECT_EQ(modal[i].first, m["point"].get<std::string>());
    ASSERT_EQ(cells.size(), 11u);
    ExpectSame(cells[1], Or(m["speed_rpm"]), "speed");
    ExpectSame(cells[2], Or(m["fn_test_Hz"]), "fn test");
    ExpectSame(cells[3], Or(m["fn_model_Hz"]), "fn model");
    ExpectSame(cells[4], Or(m["fn_error_pct"]), "fn error");
    ExpectSame(cells[6], Or(m["zeta_test"]), "zeta test");
    ExpectSame(cells[7], Or(m["zeta_model"]), "zeta model");
    ExpectSame(cells[8], Or(m["zeta_error_pct"]), "zeta error");
    ExpectSame(cells[10], Or(fit["rms_error_db"]["per_point"][m["point"].get<std::string>()]), "rms");
  }
}

// Each point's test-against-model figure holds compare.json's tones (frequency exactly,
// measured and model magnitudes to 1e-9 dB), its order view the same tones over the point's
// speed, and the residual map one row per point.
inline void ExpectFiguresHoldCompareJson(const std::string& html, const json& cmp) {
  const json figures = Figures(html);
  ASSERT_FALSE(cmp["points"].empty());
  for (size_t i = 0; i < cmp["points"].size(); ++i) {
    const json& p = cmp["points"][i];
    const std::string id = "overlay-" + std::to_string(i + 1);
    const auto f = std::find_if(figures.begin(), figures.end(), [&](const json& x) { return x["id"] == id; });
    ASSERT_NE(f, figures.end()) << id;
    const json& test = (*f)["data"][0];
    const json& model = (*f)["data"][1];
    ASSERT_EQ(test["x"].size(), p["tones"].size()) << id;
    for (size_t k = 0; k < p["tones"].size(); ++k) {
      const json& t = p["tones"][k];
      EXPECT_EQ(test["x"][k].get<double>(), t["frequency_Hz"].get<double>());
      EXPECT_NEAR(20 * std::log10(test["y"][k].get<double>()), t["measured_db"].get<double>(), 1e-9) << id << " tone " << k;
      EXPECT_NEAR(20 * std::log10(model["y"][k].get<double>()), t["model_db"].get<double>(), 1e-9) << id << " tone " << k;
    }
    if (p["speed_rpm"].get<double>() > 0) {
      const json& order = (*f)["order"]["data"][0];
      EXPECT_NEAR(order["x"][0].get<double>(), p["tones"][0]["frequency_Hz"].get<double>() / (p["speed_rpm"].get<double>() / 60),
                  1e-12);
    }
  }
  const auto map = std::find_if(figures.begin(), figures.end(), [](const json& x) { return x["id"] == "residual-map"; });
  ASSERT_NE(map, figures.end());
  EXPECT_EQ((*map)["data"][0]["z"].size(), cmp["points"].size());
}

}  // namespace ttfit::testing::report_page
