// The fitted model file of every shipped campaign (configs/campaigns/*/calibrate*.yaml): a short
// linear fit (one start, a few LM iterations, no time-domain polish: the file is what is under
// test, not the optimum), WriteFitOutputs, and then fitted_model.yaml must
//   - load, and give every fitted parameter exactly fit.json's value (1e-12 relative) and every
//     other parameter the fitted model's,
//   - give the same TTFRF as the fitted model in memory at a few tones and speeds (1e-9),
//   - keep the model file's comment lines, in order, under the "# Fitted by" line.
// A CALIB with a polish also writes the polish's file: its held parameters carry the linear
// fit's values although the polish does not fit them.
#include "estimation/calibration/calibration.hpp"
#include "estimation/data/dataset.hpp"
#include "estimation/data/mat_file.hpp"
#include "tests/estimation/calibration/synthetic_helpers.hpp"
#include "tests/shipped_calibs.hpp"
#include "models/assembly.hpp"
#include "models/linear.hpp"
#include "models/model_loader.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <complex>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

namespace ttfit::calibration {
namespace {

namespace fs = std::filesystem;

std::string ReadText(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::vector<std::string> CommentLines(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    const auto h = line.find(" #");
    if (line.rfind('#', 0) == 0) out.push_back(line);
    else if (h != std::string::npos) out.push_back(line.substr(h));
  }
  return out;
}

bool Near(double a, double b, double rel) { return a == b || std::abs(a - b) <= rel * std::max(std::abs(a), std::abs(b)); }

// fit.mat read back: every variable of the file (a variable the test does not check fails it)
// exactly as fit.json holds it (NaN where fit.json has null), the CALIB's paths and targets, and
// one TTFRF row per point and fitted tone: the data exactly; the model against the fitted model
// file reloaded, by the linear TTFRF at the point's operating point (1e-8, as below) where the
// point's tones were played one at a time, by the problem's own evaluation where they were
// played together (multi-tone records: that evaluation is the describing function of the record).
void ExpectFitMatHoldsTheFit(const fs::path& mat, const nlohmann::json& js, const Problem& p, const FitResult& r,
                             const models::Model& reloaded) {
  std::set<std::string> checked;
  const auto var = [&](const char* name) {
    checked.insert(name);
    return data::ReadMatVariable(mat.string(), name);
  };
  const auto column = [&](const char* name, size_t n) {
    const data::MatVariable v = var(name);
    EXPECT_EQ(v.matlab_class, "double") << name;
    EXPECT_EQ(v.rows, n) << name;
    EXPECT_EQ(v.cols, n ? 1u : 0u) << name;
    return v.numbers;
  };
  const auto text = [&](const char* name) {
    const data::MatVariable v = var(name);
    EXPECT_EQ(v.matlab_class, "char") << name;
    return v.texts.size() == 1 ? v.texts[0] : std::string("<not one row>");
  };
  const auto same = [](double mat_value, const nlohmann::json& j) {
    return j.is_null() ? std::isnan(mat_value) : mat_value == j.get<double>();
  };
  EXPECT_EQ(text("calib_path"), p.config().source);
  EXPECT_EQ(text("model_path"), p.config().model_path);
  EXPECT_EQ(text("dataset_path"), p.config().dataset_path);
  EXPECT_EQ(text("fit_mode"), js["mode"].get<std::string>());
  EXPECT_EQ(text("termination"), js["termination"].get<std::string>());
  EXPECT_EQ(column("converged", 1)[0], js["converged"].get<bool>() ? 1.0 : 0.0);
  for (const char* key : {"cost", "rss", "aic", "bic"}) EXPECT_TRUE(same(column(key, 1)[0], js[key])) << key;
  EXPECT_TRUE(same(column("rms_error_db", 1)[0], js["rms_error_db"]["overall"]));
  EXPECT_EQ(column("fn_target_pct", 1)[0], js["targets"]["fn_pct"].get<double>());
  EXPECT_EQ(column("zeta_target_pct", 1)[0], js["targets"]["zeta_pct"].get<double>());

  const size_t k = p.parameters().size();
  const auto names = var("param_name").texts;
  const auto units = var("param_unit").texts;
  const auto si_units = var("param_si_unit").texts;
  const auto value = column("param_value", k), err = column("param_std_error", k), lo = column("param_lower", k),
             hi = column("param_upper", k), init = column("param_initial", k), si = column("param_value_si", k),
             err_si = column("param_std_error_si", k), knot = column("param_knot_rpm", k);
  ASSERT_EQ(names.size(), k);
  for (size_t i = 0; i < k; ++i) {
    const auto& jp = js["parameters"][names[i]];
    ASSERT_TRUE(jp.is_object()) << names[i] << " is not in fit.json";
    EXPECT_EQ(names[i], p.parameters()[i].name);
    EXPECT_EQ(units[i], jp["unit"].get<std::string>()) << names[i];
    EXPECT_EQ(si_units[i], jp["si"]["unit"].get<std::string>()) << names[i];
    EXPECT_TRUE(same(value[i], jp["value"])) << names[i];
    EXPECT_TRUE(same(err[i], jp["std_error"])) << names[i];
    EXPECT_TRUE(same(lo[i], jp["lower"])) << names[i];
    EXPECT_TRUE(same(hi[i], jp["upper"])) << names[i];
    EXPECT_TRUE(same(init[i], jp["initial"])) << names[i];
    EXPECT_TRUE(same(si[i], jp["si"]["value"])) << names[i];
    EXPECT_TRUE(same(err_si[i], jp["si"]["std_error"])) << names[i];
    EXPECT_TRUE(jp.contains("knot_rpm") ? knot[i] == jp["knot_rpm"].get<double>() : std::isnan(knot[i])) << names[i];
  }
  const data::MatVariable corr = var("param_correlation");
  ASSERT_EQ(corr.rows, k);
  ASSERT_EQ(corr.cols, k);
  for (size_t i = 0; i < k; ++i) {
    for (size_t j = 0; j < k; ++j) {
      EXPECT_TRUE(same(corr.numbers[j * k + i], js["correlation"]["matrix"][i][j])) << i << "," << j;
    }
  }

  const size_t np = js["modal"].size();
  const auto ids = var("point_id").texts;
  const auto speed = column("point_speed_rpm", np), rms = column("point_rms_error_db", np);
  std::map<std::string, std::vector<double>> modal;
  for (const char* key : {"fn_test_Hz", "fn_model_Hz", "zeta_test", "zeta_model", "fn_error_pct", "zeta_error_pct"}) {
    modal[key] = column(key, np);
  }
  const auto fn_pass = column("fn_pass", np), zeta_pass = column("zeta_pass", np);
  ASSERT_EQ(ids.size(), np);
  for (size_t i = 0; i < np; ++i) {
    const auto& row = js["modal"][i];
    EXPECT_EQ(ids[i], row["point"].get<std::string>());
    EXPECT_EQ(speed[i], row["speed_rpm"].get<double>());
    for (const auto& [key, v] : modal) EXPECT_TRUE(same(v[i], row[key])) << ids[i] << " " << key;
    EXPECT_EQ(fn_pass[i], row["fn_pass"].get<bool>() ? 1.0 : 0.0) << ids[i];
    EXPECT_EQ(zeta_pass[i], row["zeta_pass"].get<bool>() ? 1.0 : 0.0) << ids[i];
    EXPECT_TRUE(same(rms[i], js["rms_error_db"]["per_point"][ids[i]])) << ids[i];
  }

  size_t n = 0;
  for (const auto& pt : p.points()) n += pt.frequency_Hz.size();
  const auto which = column("ttfrf_point", n), f = column("ttfrf_freq_Hz", n), test = column("ttfrf_test", n),
             model = column("ttfrf_model", n), model_ph = column("ttfrf_model_phase_deg", n),
             test_ph = column("ttfrf_test_phase_deg", n), coherence = column("ttfrf_coherence", n);
  size_t row = 0;
  for (size_t q = 0; q < p.points().size(); ++q) {
    const PointData& pt = p.points()[q];
    const models::Ttfrf t = pt.records.empty()
                                ? models::ComputeTtfrf(models::Assembly(*reloaded.network, reloaded.parameters.values(), pt.op), pt.frequency_Hz)
                                : p.ModelTtfrf(r.full_params_si, static_cast<int>(q));
    for (size_t i = 0; i < pt.frequency_Hz.size(); ++i, ++row) {
      EXPECT_EQ(which[row], static_cast<double>(q + 1));
      EXPECT_EQ(f[row], pt.frequency_Hz[i]);
      EXPECT_EQ(test[row], pt.measured_mag[i]);
      EXPECT_EQ(!std::isnan(test_ph[row]), pt.has_phase);
      if (pt.has_phase) {
        EXPECT_EQ(test_ph[row], pt.phase_deg[i]);
      }
      EXPECT_EQ(!std::isnan(coherence[row]), pt.has_coherence);
      if (pt.has_coherence) {
        EXPECT_NEAR(coherence[row], pt.sqrt_coherence[i] * pt.sqrt_coherence[i], 1e-15);
      }
      EXPECT_LE(std::abs(model[row] - t.magnitude[i]), 1e-8 * t.magnitude[i]) << pt.id << " " << pt.frequency_Hz[i] << " Hz";
      EXPECT_LE(std::abs(std::remainder(model_ph[row] - t.phase_deg[i], 360.0)), 1e-6) << pt.id << " " << pt.frequency_Hz[i] << " Hz";
    }
  }
  const std::vector<std::string> all = data::MatVariableNames(mat.string());
  EXPECT_EQ(std::set<std::string>(all.begin(), all.end()), checked) << "a variable of fit.mat the test does not check";
}

class ShippedFittedModel : public ::testing::TestWithParam<std::string> {};

TEST(ShippedFittedModelList, EveryCampaignCalibIsCovered) {
  const auto calibs = ttfit::testing::ShippedCalibs();
  EXPECT_GE(calibs.size(), 13u);  // 8 campaigns, 5 of them with an effects CALIB
}

TEST_P(ShippedFittedModel, ReloadsWithTheFittedValuesTtfrfAndComments) {
  CalibConfig c = LoadCalibConfig(GetParam());
  ASSERT_TRUE(fs::exists(c.dataset_path)) << "shipped dataset missing: " << c.dataset_path;
  ASSERT_EQ(c.mode, EvalMode::Linear) << "a shipped CALIB fits linearly first";
  const bool polish = c.polish.enabled;
  c.polish.enabled = false;  // only the linear stage runs here
  c.solver.multistart = 1;
  c.solver.global = GlobalAlgorithm::None;
  c.solver.include_initial = true;
  c.solver.max_iterations = 3;
  c.solver.progress = false;
  const data::Dataset ds = data::ReadDataset(c.dataset_path);
  const Problem p(c, models::LoadModel(c.model_path), ds);
  const FitResult r = RunFit(p);
  ASSERT_EQ(r.full_params_si.size(), static_cast<size_t>(p.model().parameters.size()));
  // the fit moved something, so the file has values to write
  bool moved = false;
  for (const auto& fp : p.parameters()) moved = moved || r.full_params_si[static_cast<size_t>(fp.index)] != fp.initial_si;
  EXPECT_TRUE(moved);

  const fs::path dir = fs::temp_directory_path() / ("ttfit_fitted_model_" + fs::path(GetParam()).parent_path().filename().string() +
                                                    "_" + fs::path(GetParam()).stem().string());
  fs::remove_all(dir);
  WriteFitOutputs(dir.string(), p, r);
  const std::string text = ReadText(dir / "fitted_model.yaml");
  ASSERT_EQ(text.rfind("# Fitted by ttfit fit from " + c.model_path + " (calibration " + c.source + ")\n", 0), 0u)
      << text.substr(0, 200);
  // comments of the model file, all of them, in order
  EXPECT_EQ(CommentLines(text.substr(text.find('\n') + 1)), CommentLines(ReadText(c.model_path)));

  const models::Model back = models::LoadModel((dir / "fitted_model.yaml").string());
  const models::Model fitted = FittedModel(p, r);
  ASSERT_EQ(back.parameters.size(), fitted.parameters.size());
  for (int i = 0; i < back.parameters.size(); ++i) {
    EXPECT_EQ(back.parameters.info(i).path, fitted.parameters.info(i).path);
    EXPECT_TRUE(Near(back.parameters[i], fitted.parameters[i], 1e-12))
        << fitted.parameters.info(i).path << ": " << back.parameters[i] << " vs " << fitted.parameters[i];
  }
  std::ifstream js_in(dir / "fit.json");
  const auto js = nlohmann::json::parse(js_in);
  ASSERT_EQ(js["parameters"].size(), p.parameters().size());
  for (const auto& fp : p.parameters()) {
    const double want = js["parameters"][fp.name]["si"]["value"].get<double>();
    EXPECT_TRUE(Near(back.parameters.Get(fp.name), want, 1e-12)) << fp.name << ": " << back.parameters.Get(fp.name) << " vs " << want;
  }

  ExpectFitMatHoldsTheFit(dir / "fit.mat", js, p, r, back);

  // TTFRF of the file against the fitted model in memory: first and last point, three tones each
  for (const size_t k : {size_t{0}, p.points().size() - 1}) {
    const PointData& pt = p.points()[k];
    const std::vector<double> f = {pt.frequency_Hz.front(), pt.frequency_Hz[pt.frequency_Hz.size() / 2], pt.frequency_Hz.back()};
    const models::Ttfrf a = models::ComputeTtfrf(models::Assembly(*fitted.network, fitted.parameters.values(), pt.op), f);
    const models::Ttfrf b = models::ComputeTtfrf(models::Assembly(*back.network, back.parameters.values(), pt.op), f);
    ASSERT_EQ(a.value.size(), b.value.size());
    for (size_t j = 0; j < a.value.size(); ++j) {
      // 1e-8: the steady state is solved to 1e-10 of the force scale (models/assembly.cpp); behind an
      // open converter the pump speed comes from that solve, and values equal to 1e-12 can end
      // it on another last iterate: 1.4e-9 relative measured (open_tc_b); locked models: < 1e-12
      EXPECT_LE(std::abs(a.value[j] - b.value[j]), 1e-8 * std::abs(a.value[j]))
          << pt.id << " at " << f[j] << " Hz: " << a.value[j] << " vs " << b.value[j];
    }
  }

  if (polish) {
    // the polish's problem starts at this fit; its file must carry the held parameters too
    const CalibConfig full = LoadCalibConfig(GetParam());
    const Problem tp(PolishCalibConfig(full, p, r), FittedModel(p, r), ds);
    const std::string polished = FittedModelYaml(tp, r.full_params_si);
    const models::Model pm = models::LoadModelFromString(polished, "polish.yaml");
    for (int i = 0; i < pm.parameters.size(); ++i) {
      EXPECT_TRUE(Near(pm.parameters[i], fitted.parameters[i], 1e-12)) << "polish file: " << pm.parameters.info(i).path;
    }
  }
}

// The fitted model is written into the model file's text; a file that no longer describes the
// problem's model (edited during the fit, or a problem built from another model) is refused
// instead of receiving values at the wrong places.
TEST(FittedModelFile, AModelFileThatNoLongerMatchesTheFitIsAnError) {
  const std::string models_dir = std::string(TTFIT_SOURCE_DIR) + "/configs/models/";
  const models::Model ptva = models::LoadModel(models_dir + "ptva_sun.yaml");
  CalibConfig c;
  c.source = "calib.yaml";
  c.model_path = models_dir + "dyno_2dof.yaml";  // not the model the problem holds
  c.dataset_path = "synthetic.h5";
  c.solver.progress = false;
  ParameterConfig pc;
  pc.path = "shaft.stiffness";
  pc.lower = "900 Nm/rad";
  pc.upper = "1700 Nm/rad";
  pc.where = "calib.yaml: parameters[0]";
  c.parameters = {pc};
  const Problem p(c, ptva, testing::PerfectDataset(ptva, {0}, testing::Tones(5, 40, 1)));
  try {
    FittedModelYaml(p, ptva.parameters.values());
    ADD_FAILURE() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("dyno_2dof.yaml: the model file no longer matches the fitted model"), std::string::npos)
        << e.what();
  }
}

std::string TestName(const ::testing::TestParamInfo<std::string>& info) {
  std::string n = fs::path(info.param).parent_path().filename().string() + "_" + fs::path(info.param).stem().string();
  std::replace_if(n.begin(), n.end(), [](char ch) { return !std::isalnum(static_cast<unsigned char>(ch)); }, '_');
  return n;
}

INSTANTIATE_TEST_SUITE_P(Campaigns, ShippedFittedModel, ::testing::ValuesIn(ttfit::testing::ShippedCalibs()), TestName);

}  // namespace
}  // namespace ttfit::calibration
