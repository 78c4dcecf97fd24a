// A report of results whose names come from users (point ids, parameter and table names, file
// paths) with HTML and script syntax in them: the text is shown, never run or parsed as markup.
// No "<" of a name reaches the page unescaped, a "</script>" in a name cannot end the embedded
// figures, figure ids (HTML ids and SVG file names) are plain, and the page loads in the browser
// without a script error.
#include "report/browser.hpp"
#include "report/report.hpp"
#include "tests/cli/run_command.hpp"
#include "tests/report/report_page.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <regex>
#include <string>

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

const std::string kHostile = "<img src=x onerror=alert(1)>\"'&</script><b>/..";

size_t Count(const std::string& s, const std::string& what) {
  size_t n = 0;
  for (size_t p = s.find(what); p != std::string::npos; p = s.find(what, p + 1)) ++n;
  return n;
}

TEST(ReportEscaping, NamesWithMarkupAreShownAsText) {
  const fs::path dir = ttfit::testing::TempPath("report_escape", "fit");
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::ofstream(dir / "manifest.json") << json{{"format", "ttfit-output"}, {"command", "fit"}, {"status", "complete"}}.dump();
  const std::string point = "p" + kHostile, table = "fric" + kHostile;
  json tones = json::array();
  for (int k = 0; k < 5; ++k) {
    tones.push_back({{"frequency_Hz", 5.0 + k}, {"measured_db", 1.0 * k}, {"model_db", 1.1 * k}, {"residual_db", 0.1 * k}});
  }
  json cmp = {{"format", "ttfit-compare"}, {"calib", kHostile + ".yaml"}, {"model", kHostile}, {"dataset", kHostile},
              {"points", json::array({{{"point", point}, {"speed_rpm", 1000}, {"tones", tones},
                                       {"fn", {{"test", 7.0}, {"model", 7.1}}}}})},
              {"flags", json::array({{{"sentence", kHostile}}})}};
  std::ofstream(dir / "compare.json") << cmp.dump();
  json params = json::object();
  for (int k = 0; k < 2; ++k) {
    params[table + "[" + std::to_string(k) + "]"] = {{"value", 1.0 + k}, {"std_error", 0.1}, {"lower", 0.0}, {"upper", 10.0},
                                                     {"initial", 1.0}, {"unit", kHostile}, {"knot_rpm", 1000.0 * (k + 1)},
                                                     {"flags", json::array({kHostile})}};
  }
  json fit = {{"mode", kHostile}, {"parameters", params}, {"converged", true}, {"termination", kHostile},
              {"modal", json::array({{{"point", point}, {"speed_rpm", 1000}, {"fn_test_Hz", 7.0}, {"fn_model_Hz", 7.1}}})},
              {"warnings", json::array({kHostile})}};
  std::ofstream(dir / "fit.json") << fit.dump();

  const std::string html = ttfit::report::BuildReport(dir.string());
  const auto around = [&](size_t at) { return at == std::string::npos ? std::string() : html.substr(at > 200 ? at - 200 : 0, 300); };
  EXPECT_EQ(html.find("<img"), std::string::npos) << around(html.find("<img"));
  // in the embedded figures a name keeps its text, its "<" written \u003c: no "</script" can end them
  EXPECT_NE(html.find("\\u003cimg src=x onerror=alert(1)>"), std::string::npos);
  EXPECT_EQ(Count(html, "</script>"), Count(html, "<script"));   // every script ends where it should
  EXPECT_NE(html.find("&lt;img src=x onerror=alert(1)&gt;"), std::string::npos);  // shown as text
  // the figures still parse and hold the names as they are
  const json figures = ttfit::testing::report_page::Figures(html);
  ASSERT_FALSE(figures.empty());
  bool named = false;
  for (const json& f : figures) {
    EXPECT_TRUE(std::regex_match(f["id"].get<std::string>(), std::regex("[A-Za-z0-9_.-]+"))) << f["id"];
    named = named || f["title"].get<std::string>().find(point) != std::string::npos;
  }
  EXPECT_TRUE(named);
  const auto rows = ttfit::testing::report_page::Rows(html, "parameter-table", "parameter");
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[0].first, table + "[0]");  // the attribute gives the name back exactly

  const auto browser = ttfit::report::FindBrowser();
  ASSERT_TRUE(browser) << "no headless browser (scripts/setup installs Debian's chromium)";
  std::ofstream(dir / "report.html") << html;
  const std::string dom = ttfit::report::DumpDom(*browser, (dir / "report.html").string());
  EXPECT_EQ(ttfit::testing::report_page::BodyAttr(dom, "data-ttfit-errors"), "[]");
  EXPECT_EQ(ttfit::testing::report_page::BodyAttr(dom, "data-ttfit-ready"), "1");
  EXPECT_EQ(dom.find("<img"), std::string::npos);  // nothing of a name became an element
  fs::remove_all(dir);
}

}  // namespace
