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

std::vector<std::string> ShippedCalibs() {
  std::vector<std::string> out;
  for (const auto& d : fs::directory_iterator(fs::path(TTFIT_SOURCE_DIR) / "configs/campaigns")) {
    if (!d.is_directory()) continue;
    for (const auto& f : fs::directory_iterator(d.path())) {
      const std::string name = f.path().filename().string();
      if (name.rfind("calibrate", 0) == 0 && f.path().extension() == ".yaml") out.push_back(f.path().string());
    }
  }
  std::sort(out.begin(), out.end());
  return out;
}

double Or(const json& v) { return v.is_number() ? v.get<double>() : NAN; }

void ExpectSame(double shown, double file, const std::string& what) {
  if (std::isnan(file)) {
    EXPECT_TRUE(std::isnan(shown)) << what;
  } else {
    EXPECT_EQ(shown, file) << what;
  }
}

class ShippedReport : public ::testing::TestWithParam<std::string> {};

TEST(ShippedReportList, EveryCampaignCalibIsCovered) { EXPECT_GE(ShippedCalibs().size(), 13u); }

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

  const auto params = Rows(html, "parameter-table", "parameter");
  ASSERT_EQ(params.size(), fit["parameters"].size());
  for (const auto& [name, cells] : params) {
    ASSERT_TRUE(fit["parameters"].contains(name)) << name;
    const json& q = fit["parameters"][name];
    ASSERT_EQ(cells.size(), 8u) << name;
    ExpectSame(cells[1], Or(q["value"]), name + " value");
    ExpectSame(cells[2], Or(q["std_error"]), name + " std_error");
    ExpectSame(cells[4], Or(q["lower"]), name + " lower");
    ExpectSame(cells[5], Or(q["upper"]), name + " upper");
    ExpectSame(cells[6], Or(q["initial"]), name + " initial");
  }
  const auto modal = Rows(html, "modal-table", "point");
  ASSERT_EQ(modal.size(), fit["modal"].size());
  for (size_t i = 0; i < modal.size(); ++i) {
    const json& m = fit["modal"][i];
    const auto& cells = modal[i].second;
    EXPECT_EQ(modal[i].first, m["point"].get<std::string>());
    ASSERT_EQ(cells.size(), 11u);
    ExpectSame(cells[2], Or(m["fn_test_Hz"]), "fn test");
    ExpectSame(cells[3], Or(m["fn_model_Hz"]), "fn model");
    ExpectSame(cells[4], Or(m["fn_error_pct"]), "fn error");
    ExpectSame(cells[6], Or(m["zeta_test"]), "zeta test");
    ExpectSame(cells[7], Or(m["zeta_model"]), "zeta model");
    ExpectSame(cells[8], Or(m["zeta_error_pct"]), "zeta error");
    ExpectSame(cells[10], Or(fit["rms_error_db"]["per_point"][m["point"].get<std::string>()]), "rms");
  }
  const json figures = Figures(html);
  ASSERT_FALSE(cmp["points"].empty());
  for (size_t i = 0; i < cmp["points"].size(); ++i) {
    const json& pt = cmp["points"][i];
    const std::string id = "overlay-" + std::to_string(i + 1);
    const auto f = std::find_if(figures.begin(), figures.end(), [&](const json& x) { return x["id"] == id; });
    ASSERT_NE(f, figures.end()) << id;
    const json& test = (*f)["data"][0];
    const json& model = (*f)["data"][1];
    ASSERT_EQ(test["x"].size(), pt["tones"].size()) << id;
    for (size_t k = 0; k < pt["tones"].size(); ++k) {
      const json& t = pt["tones"][k];
      EXPECT_EQ(test["x"][k].get<double>(), t["frequency_Hz"].get<double>());
      const double mt = test["y"][k].get<double>(), mm = model["y"][k].get<double>();
      EXPECT_NEAR(20 * std::log10(mt), t["measured_db"].get<double>(), 1e-9) << id << " tone " << k;
      EXPECT_NEAR(20 * std::log10(mm), t["model_db"].get<double>(), 1e-9) << id << " tone " << k;
    }
  }
  const auto map = std::find_if(figures.begin(), figures.end(), [](const json& x) { return x["id"] == "residual-map"; });
  ASSERT_NE(map, figures.end());
  EXPECT_EQ((*map)["data"][0]["z"].size(), cmp["points"].size());
  fs::remove_all(dir);
}

std::string TestName(const ::testing::TestParamInfo<std::string>& info) {
  std::string n = fs::path(info.param).parent_path().filename().string() + "_" + fs::path(info.param).stem().string();
  std::replace_if(n.begin(), n.end(), [](char ch) { return !std::isalnum(static_cast<unsigned char>(ch)); }, '_');
  return n;
}

INSTANTIATE_TEST_SUITE_P(Campaigns, ShippedReport, ::testing::ValuesIn(ShippedCalibs()), TestName);

}  // namespace
