// `ttfit diagnose --rounds auto` end to end on the shipped one_stage_td_locked baseline, as a
// user runs it (with the virtual-test confirmation): the finding on screen, the augmented model
// and CALIB that `ttfit fit` reads back to the same fit, diagnosis.json and history.json that
// parse and agree with each other, the originals untouched.
#include "report/browser.hpp"
#include "tests/cli/run_command.hpp"
#include "tests/report/report_page.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <unistd.h>

namespace {

namespace fs = std::filesystem;

using ::testing::HasSubstr;
using ttfit::testing::RunCommand;

const fs::path kRoot = TTFIT_SOURCE_DIR;
const std::string kBin = TTFIT_BINARY;
const fs::path kCampaign = kRoot / "configs/campaigns/one_stage_td_locked";

fs::path Temp(const std::string& name) { return ttfit::testing::TempPath("diagnosescn", name); }

std::string Read(const fs::path& p) { return ttfit::testing::ReadFile(p); }

TEST(CliDiagnose, RoundsAutoWritesFilesThatFitReadsBackToTheSameFit) {
  const fs::path out = Temp("auto");
  fs::remove_all(out);
  const std::string calib_before = Read(kCampaign / "calibrate.yaml");
  const std::string model_before = Read(kCampaign / "baseline.yaml");
  std::string text;
  ASSERT_EQ(RunCommand(kBin + " diagnose " + (kCampaign / "calibrate.yaml").string() + " --rounds auto --quiet --out " +
                           out.string(),
                       &text),
            0)
      << text;
  EXPECT_THAT(text, HasSubstr("finding: speed_friction on damper_fric"));
  EXPECT_THAT(text, HasSubstr("no missing effect found"));
  EXPECT_THAT(text, HasSubstr("may have absorbed viscous_damping on pump_turbine-hub"));
  EXPECT_THAT(text, HasSubstr("next: ttfit fit " + out.string() + "/calibrate_r1.yaml --out fit_r1"));
  EXPECT_EQ(Read(kCampaign / "calibrate.yaml"), calib_before);  // originals never written
  EXPECT_EQ(Read(kCampaign / "baseline.yaml"), model_before);
  for (const char* f : {"model_r1.yaml", "calibrate_r1.yaml", "diagnosis.json", "history.json", "summary.txt",
                        "manifest.json"}) {
    EXPECT_TRUE(fs::exists(out / f)) << f;
  }
  EXPECT_FALSE(fs::exists(out / "model_r2.yaml"));
  const auto history = nlohmann::json::parse(Read(out / "history.json"));
  ASSERT_EQ(history["format"], "ttfit-history");
  ASSERT_EQ(history["revisions"].size(), 2u);
  const double rms0 = history["revisions"][0]["rms_error_db"].get<double>();
  const double rms1 = history["revisions"][1]["rms_error_db"].get<double>();
  EXPECT_GE(rms0 / rms1, 5);
  const auto diagnosis = nlohmann::json::parse(Read(out / "diagnosis.json"));
  ASSERT_EQ(diagnosis["rounds"].size(), 2u);
  EXPECT_EQ(diagnosis["rounds"][0]["winner"], 1);
  EXPECT_EQ(diagnosis["rounds"][0]["candidates"][0]["effect"], "speed_friction");
  EXPECT_TRUE(diagnosis["rounds"][1]["winner"].is_null());
  EXPECT_NEAR(diagnosis["stages"][1]["fit"]["rms_error_db"].get<double>(), rms1, 1e-12);

  // the written CALIB, run by ttfit fit (linear, as diagnosis fitted it), gives the same fit
  const fs::path fit = Temp("fit_r1");
  fs::remove_all(fit);
  ASSERT_EQ(RunCommand(kBin + " fit " + (out / "calibrate_r1.yaml").string() + " --quiet --out " + fit.string(), &text),
            0)
      << text;
  const auto fj = nlohmann::json::parse(Read(fit / "fit.json"));
  EXPECT_NEAR(fj["rms_error_db"]["overall"].get<double>(), rms1, 1e-6 * rms1);
  EXPECT_THAT(Read(out / "model_r1.yaml"), HasSubstr("# Written by ttfit diagnose (round 1)"));
  EXPECT_THAT(Read(out / "calibrate_r1.yaml"), HasSubstr("model: model_r1.yaml"));

  // the report of the diagnosis: one history point per revision, the ranked candidates, each
  // candidate's residual map; it loads in the browser with every chart drawn
  ASSERT_EQ(RunCommand(kBin + " report " + out.string() + " --no-svg --quiet", &text), 0) << text;
  const std::string html = Read(out / "report.html");
  const auto figures = ttfit::testing::report_page::Figures(html);
  const auto hist = std::find_if(figures.begin(), figures.end(), [](const auto& f) { return f["id"] == "history"; });
  ASSERT_NE(hist, figures.end());
  EXPECT_EQ((*hist)["data"][0]["x"].size(), history["revisions"].size());
  EXPECT_EQ((*hist)["data"][0]["y"][1].get<double>(), rms1);
  EXPECT_EQ(ttfit::testing::report_page::Rows(html, "history-table", "revision").size(), history["revisions"].size());
  const auto map = std::find_if(figures.begin(), figures.end(), [](const auto& f) { return f["id"] == "diagnosis-r1-map"; });
  ASSERT_NE(map, figures.end());  // before, and one map per evaluated candidate
  size_t evaluated = 0;
  for (const auto& c : diagnosis["rounds"][0]["candidates"]) evaluated += c["evaluated"].get<bool>() ? 1 : 0;
  EXPECT_EQ((*map)["data"].size(), 1 + evaluated);
  EXPECT_THAT(html, HasSubstr("<tr class=\"winner\">"));
  const auto browser = ttfit::report::FindBrowser();
  ASSERT_TRUE(browser) << "no headless browser (scripts/setup installs Debian's chromium)";
  const std::string dom = ttfit::report::DumpDom(*browser, (out / "report.html").string());
  EXPECT_EQ(ttfit::testing::report_page::BodyAttr(dom, "data-ttfit-errors"), "[]");
  const auto check = nlohmann::json::parse(ttfit::testing::report_page::BodyAttr(dom, "data-ttfit-check"));
  EXPECT_EQ(check.size(), figures.size());
  for (const auto& c : check) EXPECT_GT(c["marks"].get<int>(), 0) << c.dump();
  fs::remove_all(out);
  fs::remove_all(fit);
}

}  // namespace
