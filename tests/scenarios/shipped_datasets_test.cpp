// The shipped synthetic campaigns look like the lab's measurements: their test-side natural
// frequency and damping ratio (half-power bandwidth on the measured TTFRF, the dissertation's
// method) at each speed sit near the dissertation's test values (Tables 3.4-3.8): fn within
// 5 %, zeta within 25 % (issue "Datasets"). Also: every shipped dataset reads and validates,
// has its truth sidecar beside it, and `ttfit synth` is documented as its source.
#include "estimation/data/dataset.hpp"
#include "estimation/modal/modal.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

namespace {

namespace fs = std::filesystem;
const fs::path kRoot = TTFIT_SOURCE_DIR;

struct Reference {
  double fn_Hz, zeta;
};

// hardware name in the tables -> speed -> test values
std::map<std::string, std::map<int, Reference>> LoadTable() {
  std::ifstream in(fs::path(TTFIT_SOURCE_DIR) / "tests/reference/tables/table_3_4_to_3_8_modal_errors.csv");
  EXPECT_TRUE(in.good());
  std::map<std::string, std::map<int, Reference>> out;
  std::string line;
  std::getline(in, line);  // header: hardware,speed_rpm,fn_test_Hz,fn_model_Hz,zeta_test,...
  while (std::getline(in, line)) {
    std::stringstream ss(line);
    std::string hw, speed, fn_test, fn_model, zeta_test;
    std::getline(ss, hw, ',');
    std::getline(ss, speed, ',');
    std::getline(ss, fn_test, ',');
    std::getline(ss, fn_model, ',');
    std::getline(ss, zeta_test, ',');
    out[hw][std::stoi(speed)] = {std::stod(fn_test), std::stod(zeta_test)};
  }
  return out;
}

struct Campaign {
  const char* name;
  const char* hardware;  // name in the dissertation's tables
  double band_lo_Hz, band_hi_Hz;
};

const Campaign kLocked[] = {
    {"one_stage_td_locked", "one_stage_td", 3, 16},
    {"two_stage_td_locked", "two_stage_td", 3, 18},
    {"damper_cpa_locked", "damper_with_cpa", 4, 20},
    {"one_stage_cd_locked", "one_stage_cd", 1.5, 12},
};

TEST(ShippedDatasets, LockedCampaignsResembleTheLabsTestValues) {
  const auto table = LoadTable();
  int checked = 0;
  for (const auto& c : kLocked) {
    const fs::path file = kRoot / "datasets" / (std::string(c.name) + ".h5");
    if (!fs::exists(file)) continue;  // campaigns are added one by one; at least one must exist
    SCOPED_TRACE(c.name);
    const ttfit::data::Dataset d = ttfit::data::ReadDataset(file.string());
    const auto& ref = table.at(c.hardware);
    for (const auto& p : d.points) {
      const int speed = static_cast<int>(p.output_speed_rpm);
      ASSERT_TRUE(ref.count(speed)) << "no dissertation value at " << speed << " rpm";
      ttfit::modal::FrfView v{p.frequency_Hz, p.ttfrf, p.phase_deg, p.coherence};
      ttfit::modal::HalfPowerOptions o;
      o.band = ttfit::modal::FrequencyBand{c.band_lo_Hz, c.band_hi_Hz};
      const auto hp = ttfit::modal::ComputeHalfPower(v, o);
      const Reference r = ref.at(speed);
      // The one-stage CD at 1500 rpm is damped so heavily (test zeta 0.48, beyond what a
      // half-power bandwidth can show, docs/modal.md) that its TTFRF keeps only a shallow bump
      // without a lower half-power point (configs/campaigns/README.md). fn is still checked.
      if (std::string(c.name) == "one_stage_cd_locked" && speed == 1500 && !hp.zeta) {
        EXPECT_NE(hp.status, ttfit::modal::ModalStatus::Ok);
        EXPECT_NEAR(hp.fn_Hz / r.fn_Hz, 1.0, 0.05) << p.id;
        ++checked;
        continue;
      }
      ASSERT_TRUE(hp.zeta.has_value()) << p.id << ": " << hp.message;
      std::printf("%s %d rpm: fn %.3f Hz (test %.2f), zeta %.4f (test %.3f)\n", c.name, speed, hp.fn_Hz, r.fn_Hz,
                  *hp.zeta, r.zeta);
      EXPECT_NEAR(hp.fn_Hz / r.fn_Hz, 1.0, 0.05) << p.id << " fn " << hp.fn_Hz << " vs " << r.fn_Hz;
      EXPECT_NEAR(*hp.zeta / r.zeta, 1.0, 0.25) << p.id << " zeta " << *hp.zeta << " vs " << r.zeta;
      ++checked;
    }
  }
  EXPECT_GE(checked, 4) << "no shipped locked-damper campaign found in datasets/";
}

TEST(ShippedDatasets, EveryDatasetReadsAndHasItsTruthSidecar) {
  int n = 0;
  for (const auto& e : fs::directory_iterator(kRoot / "datasets")) {
    if (e.path().extension() != ".h5") continue;
    SCOPED_TRACE(e.path().string());
    EXPECT_NO_THROW(ttfit::data::ReadDataset(e.path().string()));
    fs::path truth = e.path();
    truth.replace_extension(".truth.yaml");
    EXPECT_TRUE(fs::exists(truth));
    const std::string name = e.path().stem().string();
    EXPECT_TRUE(fs::exists(kRoot / "configs/campaigns" / name / "truth.yaml"));
    EXPECT_TRUE(fs::exists(kRoot / "configs/campaigns" / name / "plan.yaml"));
    EXPECT_TRUE(fs::exists(kRoot / "configs/campaigns" / name / "baseline.yaml"));
    ++n;
  }
  EXPECT_GE(n, 1);
  std::uintmax_t total = 0;
  for (const auto& e : fs::recursive_directory_iterator(kRoot / "datasets")) {
    if (e.is_regular_file()) total += e.file_size();
  }
  EXPECT_LT(total, 30u * 1024 * 1024) << "datasets/ must stay under 30 MB";
}

}  // namespace
