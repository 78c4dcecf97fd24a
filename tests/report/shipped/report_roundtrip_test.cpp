// The report read back, for every shipped campaign (configs/campaigns/*/calibrate*.yaml): a
// short linear fit (as tests/estimation/calibration/fitted_model_test.cpp: one start, three LM
// iterations, no polish: the report is under test, not the optimum) written as `ttfit fit`
// writes its folder (WriteFitOutputs, compare.json from diagnosis::Compare, manifest.json from
// an OutputFolder), then BuildReport, and from the HTML alone:
//   - the parameter table holds fit.json's every parameter, value, std error and bounds exactly;
//   - the modal table holds fit.json's every point, fn, zeta and error exactly;
//   - each point's test-against-model figure holds compare.json's tones, measured and model;
//   - the residual map has one row per point; the embedded figures parse as JSON.
#include "common/output_folder.hpp"
#include "estimation/calibration/calibration.hpp"
#include "estimation/data/dataset.hpp"
#include "estimation/diagnosis/compare.hpp"
#include "models/model_loader.hpp"
#include "report/report.hpp"
#include "tests/cli/run_command.hpp"
#include "tests/report/report_page.hpp"
#include "tests/shipped_calibs.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using namespace ttfit;
using namespace ttfit::testing::report_page;

class ShippedReport : public ::testing::TestWithParam<std::string> {};

TEST(ShippedReportList, EveryCampaignCalibIsCovered) { EXPECT_GE(ttfit::testing::ShippedCalibs().size(), 13u); }

TEST_P(ShippedReport, TablesAndFiguresReadBackAsTheFilesHoldThem) {
  calibration::CalibConfig c = calibration::LoadCalibConfig(GetParam());
  c.polish.enabled = false;
  c.solver.multistart = 1;
  c.solver.global = calibration::GlobalAlgorithm::None;
  c.solver.include_initial = true;
  c.solver.max_iterations = 3;
  c.solver.progress = false;
  const data::Dataset ds = data::ReadDataset(c.dataset_path);
  const calibration::Problem p(c, models::LoadModel(c.model_path), ds);
  const calibration::FitResult r = calibration::RunFit(p);
  const fs::path dir = ttfit::testing::TempPath("report_shipped", fs::path(GetParam()).parent_path().filename().string() + "_" +
                                                                       fs::path(GetParam()).stem().string());
  fs::remove_all(dir);
  {
    OutputFolder folder(dir.string(), "fit", false);
    folder.AddInputs({GetParam(), c.model_path, c.dataset_path});
    calibration::WriteFitOutputs(folder.Staging().string(), p, r);
    diagnosis::Comparison cmp = diagnosis::Compare(p, r.full_params_si, diagnosis::CompareOptionsFor(c));
    cmp.calib = c.source;
    diagnosis::WriteCompareOutputs(folder.Staging().string(), cmp);
    folder.Publish("complete");
  }
  const std::string html = report::BuildReport(dir.string());
  const json fit = json::parse(ttfit::testing::ReadFile(dir / "fit.json"));
  const json cmp = json::parse(ttfit::testing::ReadFile(dir / "compare.json"));

  ExpectTablesHoldFitJson(html, fit);
  ExpectFiguresHoldCompareJson(html, cmp);
  fs::remove_all(dir);
}

std::string TestName(const ::testing::TestParamInfo<std::string>& info) {
  std::string n = fs::path(info.param).parent_path().filename().string() + "_" + fs::path(info.param).stem().string();
  std::replace_if(n.begin(), n.end(), [](char ch) { return !std::isalnum(static_cast<unsigned char>(ch)); }, '_');
  return n;
}

INSTANTIATE_TEST_SUITE_P(Campaigns, ShippedReport, ::testing::ValuesIn(ttfit::testing::ShippedCalibs()), TestName);

}  // namespace
