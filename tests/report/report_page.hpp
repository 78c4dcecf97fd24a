// For the report tests: read a report page back (its embedded figures, its tables' numbers)
// and the attributes its self-check sets on <body> in a browser's dumped DOM.
#pragma once

#include <nlohmann/json.hpp>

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

}  // namespace ttfit::testing::report_page
