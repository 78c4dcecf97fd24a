// ttfit report on real output folders of the shipped one_stage_td_locked campaign (its fit and
// its compare), as a user makes and opens them: the page loads in headless Chromium from
// file:// with no network and no script error, every chart is drawn with data, a screenshot is
// written; the numbers in the tables are fit.json's; the figures' data are compare.json's; the
// same folder gives the same bytes apart from the date line; the SVG figures are written.
#include "common/provenance.hpp"
#include "report/browser.hpp"
#include "report/report.hpp"
#include "tests/cli/run_command.hpp"
#include "tests/report/report_page.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <regex>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using ttfit::testing::ReadFile;
using ttfit::testing::RunCommand;
using namespace ttfit::testing::report_page;

const fs::path kRoot = TTFIT_SOURCE_DIR;
const std::string kBin = TTFIT_BINARY;
const fs::path kOutput = fs::path(TTFIT_TEST_OUTPUT_DIR) / "report";
const fs::path kCampaign = kRoot / "configs/campaigns/one_stage_td_locked";

class ReportOfShippedCampaign : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    work_ = ttfit::testing::TempPath("report", "campaign");
    fs::remove_all(work_);
    fs::create_directories(work_);
    fs::create_directories(kOutput);
    std::string text;
    ASSERT_EQ(RunCommand(kBin + " fit " + (kCampaign / "calibrate.yaml").string() + " --quiet --out " + (work_ / "fit").string(),
                         &text),
              0)
        << text;
    ASSERT_EQ(RunCommand(kBin + " compare " + (kCampaign / "calibrate.yaml").string() + " --model " +
                             (work_ / "fit/fitted_model.yaml").string() + " --quiet --out " + (work_ / "compare").string(),
                         &text),
              0)
        << text;
    browser_ = ttfit::report::FindBrowser().value_or("");
  }
  static void TearDownTestSuite() { fs::remove_all(work_); }

  // Makes DIR's report with the CLI and checks the page in the browser; returns the HTML.
  static std::string MakeAndOpen(const fs::path& dir, const std::string& name) {
    std::string text;
    EXPECT_EQ(RunCommand(kBin + " report " + dir.string() + " --quiet", &text), 0) << text;
    const fs::path html = dir / "report.html";
    const std::string page = ReadFile(html);
    EXPECT_FALSE(browser_.empty()) << "no headless browser (scripts/setup installs Debian's chromium)";
    if (browser_.empty()) return page;
    const std::string dom = ttfit::report::DumpDom(browser_, html.string());
    EXPECT_EQ(BodyAttr(dom, "data-ttfit-ready"), "1") << "the page did not finish drawing";
    EXPECT_EQ(BodyAttr(dom, "data-ttfit-errors"), "[]");
    const json check = json::parse(BodyAttr(dom, "data-ttfit-check").empty() ? "[]" : BodyAttr(dom, "data-ttfit-check"));
    const json figures = Figures(page);
    EXPECT_GE(figures.size(), 4u);
    EXPECT_EQ(check.size(), figures.size());  // every figure drawn
    for (const json& c : check) {
      EXPECT_GT(c["traces"].get<int>(), 0) << c.dump();
      EXPECT_GT(c["points"].get<int>(), 0) << c.dump();
      EXPECT_GT(c["marks"].get<int>(), 0) << c.dump();  // drawn into the SVG, not only held as data
    }
    const fs::path png = kOutput / (name + ".png");
    ttfit::report::Screenshot(browser_, html.string(), png.string(), 1400, 2400);
    const std::string bytes = ReadFile(png);
    EXPECT_GT(bytes.size(), 20000u);  // a page of charts, not a blank one
    EXPECT_EQ(bytes.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));
    return page;
  }

  static fs::path work_;
  static std::string browser_;
};
fs::path ReportOfShippedCampaign::work_;
std::string ReportOfShippedCampaign::browser_;

TEST_F(ReportOfShippedCampaign, FitReportLoadsOfflineAndDrawsEveryChart) {
  const std::string html = MakeAndOpen(work_ / "fit", "fit_report");
  // self-contained: the markup (outside the inlined scripts) refers to nothing outside the file
  std::string markup;
  for (size_t at = 0;;) {
    const size_t open = html.find("<script", at);
    markup += html.substr(at, open == std::string::npos ? std::string::npos : open - at);
    if (open == std::string::npos) break;
    at = html.find("</script>", open);
    ASSERT_NE(at, std::string::npos);
    const std::string tag = html.substr(open, html.find('>', open) - open);
    EXPECT_EQ(tag.find("src="), std::string::npos) << tag;  // every script is inline
    at += 9;
  }
  for (const char* ref : {"src=\"http", "href=\"http", "src=\"//", "href=\"//", "<link", "<iframe", "url(http"}) {
    EXPECT_EQ(markup.find(ref), std::string::npos) << ref;
  }
  for (const char* section : {"id=\"overlay\"", "id=\"residual-map\"", "id=\"modal\"", "id=\"parameters\"",
                              "id=\"provenance\"", "id=\"fig-correlation\"", "id=\"fig-table-damper_fric.torque\""}) {
    EXPECT_NE(html.find(section), std::string::npos) << section;
  }
  // the SVG figures beside the report, one per chart
  const json figures = Figures(html);
  for (const json& f : figures) {
    const std::string svg = ReadFile(work_ / "fit/report_figures" / (f["id"].get<std::string>() + ".svg"));
    EXPECT_EQ(svg.rfind("<svg", 0), 0u) << f["id"];
    EXPECT_NE(svg.find("</svg>"), std::string::npos) << f["id"];
  }
}

TEST_F(ReportOfShippedCampaign, TablesHoldFitJsonsNumbers) {
  const std::string html = ReadFile(work_ / "fit/report.html").empty()
                               ? ttfit::report::BuildReport((work_ / "fit").string())
                               : ReadFile(work_ / "fit/report.html");
  const json fit = json::parse(ReadFile(work_ / "fit/fit.json"));
  ExpectTablesHoldFitJson(html, fit);
  const auto params = Rows(html, "parameter-table", "parameter");
  // what the table shows is the value rounded (4 significant digits for the parameters)
  const std::regex shown("<tr data-parameter=\"[^\"]*\"><td class=\"name\">[^<]*</td><td class=\"num\" data-value=\"([^\"]*)\">([^<]*)</td>");
  int seen = 0;
  for (std::sregex_iterator it(html.begin(), html.end(), shown), end; it != end; ++it, ++seen) {
    const double full = std::stod((*it)[1]), text = std::stod((*it)[2]);
    EXPECT_NEAR(text, full, 5e-4 * std::abs(full) + 1e-300) << (*it)[0];
  }
  EXPECT_EQ(seen, static_cast<int>(params.size()));
}

TEST_F(ReportOfShippedCampaign, FiguresHoldCompareJsonsTones) {
  const std::string html = ttfit::report::BuildReport((work_ / "compare").string());
  ExpectFiguresHoldCompareJson(html, json::parse(ReadFile(work_ / "compare/compare.json")));
}

TEST_F(ReportOfShippedCampaign, CompareReportLoadsOfflineAndDrawsEveryChart) {
  const std::string html = MakeAndOpen(work_ / "compare", "compare_report");
  EXPECT_NE(html.find("id=\"findings\""), std::string::npos);
}

// The order axis (what the order button shows; "#order" opens the page with it): every
// test-against-model chart is drawn again over orders of its speed, with data.
TEST_F(ReportOfShippedCampaign, OrderAxisRedrawsEveryTestAgainstModelChart) {
  ASSERT_FALSE(browser_.empty()) << "no headless browser (scripts/setup installs Debian's chromium)";
  const std::string html = (work_ / "compare/report.html").string();
  if (!fs::exists(html)) ttfit::testing::RunCommand(kBin + " report " + (work_ / "compare").string() + " --no-svg --quiet");
  const std::string dom = ttfit::report::DumpDom(browser_, html, "order");
  EXPECT_EQ(BodyAttr(dom, "data-ttfit-errors"), "[]");
  const json check = json::parse(BodyAttr(dom, "data-ttfit-check"));
  int overlays = 0;
  for (const json& c : check) {
    const std::string id = c["id"];
    if (id.rfind("overlay", 0) != 0) {
      EXPECT_EQ(c["xaxis"].get<std::string>().find("order"), std::string::npos) << id;
      continue;
    }
    ++overlays;
    EXPECT_EQ(c["xaxis"], "order (frequency / speed)") << id;
    EXPECT_GT(c["marks"].get<int>(), 0) << id;
  }
  EXPECT_GE(overlays, 5);  // every point and the one with all points
}

TEST_F(ReportOfShippedCampaign, SameFolderSameBytesApartFromTheDateLine) {
  const std::string dir = (work_ / "fit").string();
  const std::string a = ttfit::report::BuildReport(dir, {.date = "2026-01-01T00:00:00Z", .source_label = ""});
  EXPECT_EQ(a, ttfit::report::BuildReport(dir, {.date = "2026-01-01T00:00:00Z", .source_label = ""}));
  // two runs of the command: every line the same but the date line
  std::string text;
  ASSERT_EQ(RunCommand(kBin + " report " + dir + " --out " + (work_ / "r1.html").string() + " --no-svg --quiet", &text), 0) << text;
  ASSERT_EQ(RunCommand("sleep 1.1; " + kBin + " report " + dir + " --out " + (work_ / "r2.html").string() + " --no-svg --quiet", &text), 0) << text;
  const std::string r1 = ReadFile(work_ / "r1.html"), r2 = ReadFile(work_ / "r2.html");
  std::vector<std::string> l1, l2;
  for (const auto& [s, v] : {std::pair{&r1, &l1}, std::pair{&r2, &l2}}) {
    size_t start = 0;
    for (size_t nl = s->find('\n'); nl != std::string::npos; start = nl + 1, nl = s->find('\n', start)) {
      v->push_back(s->substr(start, nl - start));
    }
  }
  ASSERT_EQ(l1.size(), l2.size());
  int differing = 0;
  for (size_t i = 0; i < l1.size(); ++i) {
    if (l1[i] != l2[i]) {
      ++differing;
      EXPECT_NE(l1[i].find("id=\"report-date\""), std::string::npos) << "line " << i + 1 << " differs: " << l1[i].substr(0, 200);
    }
  }
  EXPECT_EQ(differing, 1);  // the date line, which changed with the clock
}

TEST_F(ReportOfShippedCampaign, ProvenanceNamesTheInputsWithTheirHashes) {
  const std::string html = ttfit::report::BuildReport((work_ / "fit").string());
  const json manifest = json::parse(ReadFile(work_ / "fit/manifest.json"));
  ASSERT_TRUE(manifest.contains("provenance"));
  const json& inputs = manifest["provenance"]["inputs"];
  ASSERT_GE(inputs.size(), 3u);  // the CALIB, its model and its dataset
  for (const json& in : inputs) {
    EXPECT_EQ(in["sha256"].get<std::string>(), ttfit::Sha256File(in["path"].get<std::string>()));
    EXPECT_NE(html.find(in["sha256"].get<std::string>()), std::string::npos);
  }
  EXPECT_NE(html.find(manifest["provenance"]["command_line"].get<std::string>().substr(0, 20)), std::string::npos);
}

}  // namespace
