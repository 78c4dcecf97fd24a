// Every shipped TUNE file (configs/tune/) runs, and every file it writes reads back: tune.json
// holds the result's values, the CSVs parse to the same numbers, tuned_model.yaml loads into
// the tuned parameters and evaluates to the tuned objective.
#include "estimation/tune/tune.hpp"
#include "models/model_loader.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <unistd.h>

#include <algorithm>
#include <vector>

namespace ttfit::tune {
namespace {

std::string Read(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::vector<std::vector<std::string>> Csv(const std::string& text) {
  std::vector<std::vector<std::string>> rows;
  std::istringstream is(text);
  std::string line;
  while (std::getline(is, line)) {
    std::vector<std::string> cells;
    std::string cell;
    std::istringstream ls(line);
    while (std::getline(ls, cell, ',')) cells.push_back(cell);
    rows.push_back(cells);
  }
  return rows;
}

class ShippedTune : public ::testing::TestWithParam<std::string> {};

TEST_P(ShippedTune, RunsAndEveryOutputReadsBack) {
  const std::string file = std::string(TTFIT_SOURCE_DIR) + "/configs/tune/" + GetParam();
  models::Model m;
  TuneConfig c = LoadTuneConfig(file, &m);
  c.solver.progress = false;
  const Tuner t(std::move(c), std::move(m));
  const TuneResult r = RunTune(t);
  EXPECT_TRUE(r.feasible);
  EXPECT_LE(r.after.objective_db, r.before.objective_db + 1e-9);
  const auto dir = std::filesystem::temp_directory_path() / ("ttfit_tune_" + std::to_string(::getpid()) + "_" + GetParam());
  std::filesystem::remove_all(dir);
  WriteTuneOutputs(dir.string(), t, r);

  const auto j = nlohmann::json::parse(Read(dir / "tune.json"));
  EXPECT_EQ(j["format"], "ttfit-tune");
  EXPECT_DOUBLE_EQ(j["tuned_db"].get<double>(), r.after.objective_db);
  EXPECT_DOUBLE_EQ(j["initial_db"].get<double>(), r.before.objective_db);
  ASSERT_EQ(j["parameters"].size(), r.tuned_si.size());
  for (size_t i = 0; i < r.tuned_si.size(); ++i) EXPECT_DOUBLE_EQ(j["parameters"][i]["tuned_si"].get<double>(), r.tuned_si[i]);
  ASSERT_EQ(j["points"].size(), t.config().points.size());
  for (size_t p = 0; p < t.config().points.size(); ++p) EXPECT_DOUBLE_EQ(j["points"][p]["tuned_db"].get<double>(), r.after.points[p].db);
  EXPECT_EQ(j["robustness"].size(), r.robustness.size());
  EXPECT_EQ(j.contains("confirmation"), r.confirmation.has_value());

  const auto values = Csv(Read(dir / "tuned_values.csv"));
  ASSERT_EQ(values.size(), r.tuned_si.size() + 1);
  for (size_t i = 0; i < r.tuned_si.size(); ++i) {
    const auto& p = t.config().parameters[i];
    EXPECT_EQ(values[i + 1][0], p.path);
    EXPECT_DOUBLE_EQ(std::stod(values[i + 1][5]), models::FromSi(r.tuned_si[i], p.unit, p.quantity));
  }
  const auto points = Csv(Read(dir / "points.csv"));
  ASSERT_EQ(points.size(), t.config().points.size() + 1);
  for (size_t p = 0; p < t.config().points.size(); ++p) EXPECT_DOUBLE_EQ(std::stod(points[p + 1][5]), r.after.points[p].db);
  const auto rob = Csv(Read(dir / "robustness.csv"));
  ASSERT_EQ(rob.size(), r.robustness.size() + 1);
  for (size_t i = 0; i < r.robustness.size(); ++i) EXPECT_DOUBLE_EQ(std::stod(rob[i + 1][3]), r.robustness[i].worst_change_db);
  const auto tf = Csv(Read(dir / "ttfrf.csv"));
  EXPECT_GT(tf.size(), 16u);
  if (r.confirmation) {
    const auto cf = Csv(Read(dir / "confirm.csv"));
    ASSERT_EQ(cf.size(), r.confirmation->points.size() + 1);
    for (size_t p = 0; p < r.confirmation->points.size(); ++p) {
      EXPECT_DOUBLE_EQ(std::stod(cf[p + 1][5]), r.confirmation->points[p].test_tuned_db);
    }
  }

  // the tuned model: its values are the tuned ones, and tuning from it starts at the optimum
  const models::Model tuned = models::LoadModel((dir / "tuned_model.yaml").string());
  const std::vector<double> full = t.FullParameters(r.tuned_si);
  ASSERT_EQ(tuned.parameters.size(), static_cast<int>(full.size()));
  for (int i = 0; i < tuned.parameters.size(); ++i) {
    EXPECT_NEAR(tuned.parameters[i], full[static_cast<size_t>(i)], 1e-12 * std::max(1.0, std::abs(full[static_cast<size_t>(i)])))
        << tuned.parameters.info(i).path;
  }
  TuneConfig again = t.config();
  for (size_t i = 0; i < again.parameters.size(); ++i) again.parameters[i].initial_si = tuned.parameters[again.parameters[i].index];
  const Tuner t2(again, tuned);
  EXPECT_NEAR(t2.Evaluate(t2.Initial()).objective_db, r.after.objective_db, 1e-9);
  std::filesystem::remove_all(dir);
}

const std::vector<std::string> kShipped = {"tva_den_hartog.yaml", "ptva_sun.yaml",         "ptva_ring.yaml",
                                           "tva_traditional.yaml", "damper_cpa_order.yaml", "damper_isolation.yaml"};

INSTANTIATE_TEST_SUITE_P(Configs, ShippedTune, ::testing::ValuesIn(kShipped),
                         [](const auto& info) {
                           std::string n = info.param.substr(0, info.param.size() - 5);
                           return n;
                         });

// No shipped TUNE file is left out of the list above.
TEST(ShippedTuneList, CoversEveryFile) {
  std::vector<std::string> files;
  for (const auto& e : std::filesystem::directory_iterator(std::string(TTFIT_SOURCE_DIR) + "/configs/tune")) {
    if (e.path().extension() == ".yaml") files.push_back(e.path().filename().string());
  }
  std::sort(files.begin(), files.end());
  std::vector<std::string> listed = kShipped;
  std::sort(listed.begin(), listed.end());
  EXPECT_EQ(files, listed);
}

}  // namespace
}  // namespace ttfit::tune
