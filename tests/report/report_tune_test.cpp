// ttfit report on a tune folder (the shipped sun pTVA tuning with its virtual-test
// confirmation): the page loads offline in headless Chromium without a script error, every
// chart is drawn, and the tables hold tune.json's numbers exactly.
#include "report/browser.hpp"
#include "report/report.hpp"
#include "tests/cli/run_command.hpp"
#include "tests/report/report_page.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <string>

namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using ttfit::testing::ReadFile;
using ttfit::testing::RunCommand;
using namespace ttfit::testing::report_page;

TEST(ReportOfTune, DrawsEveryChartAndHoldsTuneJsonsNumbers) {
  const fs::path dir = ttfit::testing::TempPath("report", "tune");
  fs::remove_all(dir);
  std::string text;
  ASSERT_EQ(RunCommand(std::string(TTFIT_BINARY) + " tune " + TTFIT_SOURCE_DIR + "/configs/tune/ptva_sun.yaml --quiet --out " +
                           dir.string(),
                       &text),
            0)
      << text;
  ASSERT_EQ(RunCommand(std::string(TTFIT_BINARY) + " report " + dir.string() + " --quiet", &text), 0) << text;
  const std::string html = ReadFile(dir / "report.html");
  const json tj = json::parse(ReadFile(dir / "tune.json"));
  for (const char* section : {"id=\"ttfrf\"", "id=\"design\"", "id=\"robustness\"", "id=\"confirmation\"", "id=\"solver\"",
                              "id=\"provenance\""}) {
    EXPECT_NE(html.find(section), std::string::npos) << section;
  }
  const auto params = Rows(html, "tune-parameters", "parameter");
  ASSERT_EQ(params.size(), tj["parameters"].size());
  for (size_t i = 0; i < params.size(); ++i) {
    const json& p = tj["parameters"][i];
    EXPECT_EQ(params[i].first, p["path"]);
    ExpectSame(params[i].second[1], p["initial"].get<double>(), "initial");
    ExpectSame(params[i].second[2], p["tuned"].get<double>(), "tuned");
    ExpectSame(params[i].second[4], p["lower"].get<double>(), "lower");
    ExpectSame(params[i].second[5], p["upper"].get<double>(), "upper");
  }
  const auto pts = Rows(html, "tune-points", "point");
  ASSERT_EQ(pts.size(), tj["points"].size());
  ExpectSame(pts[0].second[4], tj["points"][0]["initial_db"].get<double>(), "initial_db");
  ExpectSame(pts[0].second[5], tj["points"][0]["tuned_db"].get<double>(), "tuned_db");
  const auto rob = Rows(html, "tune-robustness", "parameter");
  ASSERT_EQ(rob.size(), tj["robustness"].size());
  for (size_t i = 0; i < rob.size(); ++i) ExpectSame(rob[i].second[3], tj["robustness"][i]["worst_change_db"].get<double>(), "worst");
  const auto cf = Rows(html, "tune-confirmation", "point");
  ASSERT_EQ(cf.size(), tj["confirmation"]["points"].size());
  ExpectSame(cf[0].second[4], tj["confirmation"]["points"][0]["test_tuned_db"].get<double>(), "test_tuned_db");
  // the TTFRF figure holds tune.json's curves
  const json figures = Figures(html);
  ASSERT_EQ(figures.size(), 3u);  // TTFRF, robustness, confirmation
  EXPECT_EQ(figures[0]["data"][1]["y"], tj["points"][0]["ttfrf"]["tuned_db"]);

  const std::string browser = ttfit::report::FindBrowser().value_or("");
  ASSERT_FALSE(browser.empty()) << "no headless browser (scripts/setup installs Debian's chromium)";
  const std::string dom = ttfit::report::DumpDom(browser, (dir / "report.html").string());
  EXPECT_EQ(BodyAttr(dom, "data-ttfit-ready"), "1");
  EXPECT_EQ(BodyAttr(dom, "data-ttfit-errors"), "[]");
  const json check = json::parse(BodyAttr(dom, "data-ttfit-check").empty() ? "[]" : BodyAttr(dom, "data-ttfit-check"));
  EXPECT_EQ(check.size(), figures.size());
  for (const json& c : check) {
    EXPECT_GT(c["traces"].get<int>(), 0) << c.dump();
    EXPECT_GT(c["marks"].get<int>(), 0) << c.dump();
  }
  fs::create_directories(fs::path(TTFIT_TEST_OUTPUT_DIR) / "report");
  ttfit::report::Screenshot(browser, (dir / "report.html").string(),
                            (fs::path(TTFIT_TEST_OUTPUT_DIR) / "report" / "tune_report.png").string(), 1400, 2400);
  fs::remove_all(dir);
}

}  // namespace
