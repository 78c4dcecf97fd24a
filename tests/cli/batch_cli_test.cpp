// ttfit batch end to end, as a user runs it, on fast shipped campaigns (seconds, so the
// sanitizer build runs it too): a batch gives each job the parameters `ttfit fit` gives it
// alone; a rerun skips up-to-date jobs and an edited CALIB reruns exactly its job; a broken
// dataset fails its job with the reason while the others complete and the batch exits 1; a
// template over datasets names its jobs by the datasets' hardware; the combined tables hold
// every job; the batch's report loads in the browser with its job reports linked.
#include "report/browser.hpp"
#include "tests/cli/run_command.hpp"
#include "tests/report/report_page.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <regex>
#include <string>

namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using ::testing::HasSubstr;
using ttfit::testing::ReadFile;
using ttfit::testing::RunCommand;

const fs::path kRoot = TTFIT_SOURCE_DIR;
const std::string kBin = TTFIT_BINARY;

fs::path Temp(const std::string& name) { return ttfit::testing::TempPath("batch", name); }

json Json(const fs::path& p) { return json::parse(ReadFile(p)); }

// A copy of a shipped CALIB in `dir` whose model, dataset and plan are absolute paths.
fs::path CopyCalib(const std::string& campaign, const fs::path& dir, const std::string& name,
                   const std::string& dataset = "") {
  const fs::path src = kRoot / "configs/campaigns" / campaign / "calibrate.yaml";
  std::string text = ReadFile(src);
  const fs::path base = src.parent_path();
  for (const char* key : {"model", "dataset", "plan"}) {
    const std::regex re(std::string("(^|\n)") + key + ": ([^ \n#]+)");
    std::smatch m;
    if (!std::regex_search(text, m, re)) continue;
    std::string value = (base / m[2].str()).lexically_normal().string();
    if (std::string(key) == "dataset" && !dataset.empty()) value = dataset;
    text.replace(static_cast<size_t>(m.position(2)), static_cast<size_t>(m.length(2)), value);
  }
  fs::create_directories(dir);
  std::ofstream(dir / name) << text;
  return dir / name;
}

class CliBatch : public ::testing::Test {
 protected:
  void SetUp() override {
    work_ = Temp(::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(work_);
    fs::create_directories(work_);
  }
  void TearDown() override { fs::remove_all(work_); }
  fs::path work_;
};

TEST_F(CliBatch, EachJobGetsTheParametersItsFitAloneGivesAndARerunSkipsIt) {
  const fs::path td = CopyCalib("one_stage_td_locked", work_ / "calibs", "td.yaml");
  const fs::path sun = CopyCalib("ptva_sun", work_ / "calibs", "sun.yaml");
  std::ofstream(work_ / "b.yaml") << "name: two\njobs:\n  - {id: td, calib: calibs/td.yaml}\n  - {id: sun, calib: calibs/sun.yaml}\n";
  const fs::path out = work_ / "out";
  std::string text;
  ASSERT_EQ(RunCommand(kBin + " batch " + (work_ / "b.yaml").string() + " --out " + out.string() + " --jobs 2", &text), 0) << text;
  EXPECT_THAT(text, HasSubstr("batch: 2/2 run (0 failed)"));
  for (const auto& [id, calib] : {std::pair{"td", td}, std::pair{"sun", sun}}) {
    const fs::path alone = work_ / (std::string("alone_") + id);
    ASSERT_EQ(RunCommand(kBin + " fit " + calib.string() + " --quiet --out " + alone.string(), &text), 0) << text;
    const json a = Json(alone / "fit.json"), b = Json(out / "jobs" / id / "fit.json");
    ASSERT_EQ(a["parameters"].size(), b["parameters"].size());
    for (const auto& [name, p] : a["parameters"].items()) {
      const double va = p["value"].get<double>(), vb = b["parameters"][name]["value"].get<double>();
      EXPECT_NEAR(vb, va, 1e-9 * std::max(1.0, std::abs(va))) << id << " " << name;
    }
    const json job = Json(out / "jobs" / id / "job.json");
    EXPECT_EQ(job["status"], "done");
    EXPECT_EQ(job["inputs_sha256"].get<std::string>().size(), 64u);
  }
  // the combined table: one column per job, every parameter of each
  const std::string csv = ReadFile(out / "parameters.csv");
  EXPECT_THAT(csv, HasSubstr("parameter,unit,td,td_std_error,td_flags,sun,sun_std_error,sun_flags\n"));
  const json batch = Json(out / "batch.json");
  EXPECT_EQ(batch["jobs"].size(), 2u);
  size_t params = 0;
  for (const char* id : {"td", "sun"}) params += Json(out / "jobs" / id / "fit.json")["parameters"].size();
  EXPECT_EQ(batch["parameters"].size(), params);  // the two jobs share no parameter name
  EXPECT_EQ(Json(out / "manifest.json")["command"], "batch");

  // rerun: nothing to do; edit one CALIB (a comment changes its bytes): exactly that job reruns
  const auto t_sun = fs::last_write_time(out / "jobs/sun/job.json");
  ASSERT_EQ(RunCommand(kBin + " batch " + (work_ / "b.yaml").string() + " --out " + out.string(), &text), 0) << text;
  EXPECT_EQ(Json(out / "batch.json")["jobs"][0]["this_run"], "up to date");
  EXPECT_EQ(Json(out / "batch.json")["jobs"][1]["this_run"], "up to date");
  std::ofstream(td, std::ios::app) << "# edited\n";
  ASSERT_EQ(RunCommand(kBin + " batch " + (work_ / "b.yaml").string() + " --out " + out.string(), &text), 0) << text;
  const json again = Json(out / "batch.json");
  EXPECT_EQ(again["jobs"][0]["this_run"], "done");
  EXPECT_EQ(again["jobs"][1]["this_run"], "up to date");
  EXPECT_EQ(fs::last_write_time(out / "jobs/sun/job.json"), t_sun);
  EXPECT_THAT(text, HasSubstr("batch: 1/1 run (0 failed), 0 running, 1 up to date"));

  // the batch's report, with each job's report beside its results
  ASSERT_EQ(RunCommand(kBin + " report " + out.string() + " --no-svg --quiet", &text), 0) << text;
  const std::string html = ReadFile(out / "report.html");
  EXPECT_TRUE(fs::exists(out / "jobs/td/report.html"));
  EXPECT_THAT(html, HasSubstr("<a href=\"jobs/td/report.html\">"));
  const auto rows = ttfit::testing::report_page::Rows(html, "batch-parameter-table", "parameter");
  ASSERT_EQ(rows.size(), params);
  const json td_fit = Json(out / "jobs/td/fit.json");
  for (const auto& [name, cells] : rows) {
    if (!td_fit["parameters"].contains(name)) continue;
    EXPECT_EQ(cells[2], td_fit["parameters"][name]["value"].get<double>()) << name;  // the td column, exactly
  }
  const auto browser = ttfit::report::FindBrowser();
  ASSERT_TRUE(browser) << "no headless browser (scripts/setup installs Debian's chromium)";
  const std::string dom = ttfit::report::DumpDom(*browser, (out / "report.html").string());
  EXPECT_EQ(ttfit::testing::report_page::BodyAttr(dom, "data-ttfit-errors"), "[]");
  for (const auto& c : json::parse(ttfit::testing::report_page::BodyAttr(dom, "data-ttfit-check"))) {
    EXPECT_GT(c["marks"].get<int>(), 0) << c.dump();
  }
}

TEST_F(CliBatch, ABrokenDatasetFailsItsJobWithTheReasonAndTheOthersComplete) {
  // the shipped dataset cut short: not an HDF5 file any more
  const std::string bytes = ReadFile(kRoot / "datasets/ptva_sun.h5");
  std::ofstream(work_ / "broken.h5", std::ios::binary) << bytes.substr(0, 600);
  CopyCalib("ptva_sun", work_ / "calibs", "broken.yaml", (work_ / "broken.h5").string());
  CopyCalib("ptva_sun", work_ / "calibs", "good.yaml");
  std::ofstream(work_ / "b.yaml") << "jobs:\n  - {id: broken, calib: calibs/broken.yaml}\n  - {id: good, calib: calibs/good.yaml}\n";
  const fs::path out = work_ / "out";
  std::string text;
  EXPECT_EQ(RunCommand(kBin + " batch " + (work_ / "b.yaml").string() + " --out " + out.string(), &text), 1) << text;
  EXPECT_THAT(text, HasSubstr("ttfit batch: 1 job failed:\n  broken: "));
  EXPECT_THAT(text, HasSubstr("broken.h5"));
  const json bad = Json(out / "jobs/broken/job.json");
  EXPECT_EQ(bad["status"], "failed");
  EXPECT_THAT(bad["reason"].get<std::string>(), HasSubstr("broken.h5"));
  EXPECT_FALSE(fs::exists(out / "jobs/broken/fit.json"));  // nothing half-done
  EXPECT_EQ(Json(out / "jobs/good/job.json")["status"], "done");
  EXPECT_EQ(Json(out / "manifest.json")["status"], "complete with failures");
  const json batch = Json(out / "batch.json");
  EXPECT_EQ(batch["failures"], 1);
  // a failed job is redone on a rerun (a fixed file may pass), the good one is not
  EXPECT_EQ(RunCommand(kBin + " batch " + (work_ / "b.yaml").string() + " --out " + out.string() + " --quiet", &text), 1);
  EXPECT_EQ(Json(out / "batch.json")["jobs"][0]["this_run"], "failed");
  EXPECT_EQ(Json(out / "batch.json")["jobs"][1]["this_run"], "up to date");
}

TEST_F(CliBatch, ATemplateOverDatasetsNamesEachJobByItsHardware) {
  // the shipped dataset twice, the second as CSV under another hardware name
  std::string text;
  ASSERT_EQ(RunCommand(kBin + " data convert " + (kRoot / "datasets/ptva_sun.h5").string() + " " + (work_ / "a.csv").string(), &text), 0)
      << text;
  std::string csv = ReadFile(work_ / "a.csv");
  csv = std::regex_replace(csv, std::regex("hardware=ptva_sun"), "hardware=ptva_sun_b", std::regex_constants::format_first_only);
  fs::create_directories(work_ / "data");
  std::ofstream(work_ / "data/b.csv") << csv;
  fs::copy_file(kRoot / "datasets/ptva_sun.h5", work_ / "data/a.h5");
  CopyCalib("ptva_sun", work_, "template.yaml");
  std::ofstream(work_ / "b.yaml") << "name: sun_builds\ntemplate: template.yaml\ndatasets: data\n";
  ASSERT_EQ(RunCommand(kBin + " batch " + (work_ / "b.yaml").string() + " --list", &text), 0) << text;
  EXPECT_THAT(text, HasSubstr("ptva_sun\t" + (work_ / "template.yaml").string() + "\t" + (work_ / "data/a.h5").string() + "\n"));
  EXPECT_THAT(text, HasSubstr("ptva_sun_b\t"));
  const fs::path out = work_ / "out";
  ASSERT_EQ(RunCommand(kBin + " batch " + (work_ / "b.yaml").string() + " --out " + out.string() + " --quiet", &text), 0) << text;
  const json a = Json(out / "jobs/ptva_sun/fit.json"), b = Json(out / "jobs/ptva_sun_b/fit.json");
  for (const auto& [name, p] : a["parameters"].items()) {  // the same data: the same fit
    EXPECT_NEAR(b["parameters"][name]["value"].get<double>(), p["value"].get<double>(), 1e-6 * std::abs(p["value"].get<double>()))
        << name;
  }
  // one cluster task: --only runs that job alone
  const fs::path one = work_ / "one";
  ASSERT_EQ(RunCommand(kBin + " batch " + (work_ / "b.yaml").string() + " --out " + one.string() + " --only ptva_sun_b --quiet", &text), 0)
      << text;
  EXPECT_TRUE(fs::exists(one / "jobs/ptva_sun_b/fit.json"));
  EXPECT_FALSE(fs::exists(one / "jobs/ptva_sun"));
  EXPECT_FALSE(fs::exists(one / "batch.json"));  // the tables are the final run's
  EXPECT_THAT(text, HasSubstr("ttfit batch: --only: no combined tables"));
  ASSERT_EQ(RunCommand(kBin + " batch " + (work_ / "b.yaml").string() + " --out " + one.string() + " --only ptva_sun --quiet", &text), 0)
      << text;
  ASSERT_EQ(RunCommand(kBin + " batch " + (work_ / "b.yaml").string() + " --out " + one.string() + " --quiet", &text), 0) << text;
  const json final_run = Json(one / "batch.json");  // the final run: both tasks' jobs up to date
  EXPECT_EQ(final_run["jobs"][0]["this_run"], "up to date");
  EXPECT_EQ(final_run["jobs"][1]["this_run"], "up to date");
}

}  // namespace
