// MATLAB v7.3 export (docs/dataset_format.md "MATLAB v7.3 export"): every shipped dataset
// written in the lab's layout, one .mat per point with its sidecar, reads back through the MAT
// import to the same dataset, exactly; the files carry MATLAB's header in the user block and
// HDF5 behind it; what the layout cannot hold is refused and nothing is left behind.
#include "estimation/data/dataset.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <string>
#include <unistd.h>
#include <vector>

namespace ttfit::data {
namespace {

namespace fs = std::filesystem;

class ShippedMat : public ::testing::TestWithParam<std::string> {};

TEST_P(ShippedMat, RoundTripsThroughTheMatImport) {
  Dataset ds = ReadDataset(std::string(TTFIT_SOURCE_DIR) + "/datasets/" + GetParam() + ".h5");
  DropRecords(ds);
  const fs::path dir = fs::temp_directory_path() / ("ttfit_mat_" + std::to_string(::getpid()) + "_" + GetParam());
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::vector<std::string> files = ExportMat(ds, (dir / "campaign.mat").string());
  ASSERT_EQ(files.size(), ds.points.size());
  Dataset back;
  for (size_t k = 0; k < files.size(); ++k) {
    // MATLAB's header in the user block, the HDF5 signature at 512
    std::ifstream in(files[k], std::ios::binary);
    std::string head(520, '\0');
    in.read(head.data(), 520);
    EXPECT_EQ(head.rfind("MATLAB 7.3 MAT-file", 0), 0u) << files[k];
    EXPECT_EQ(head.substr(124, 4), std::string("\x00\x02IM", 4)) << files[k];
    EXPECT_EQ(head.substr(512, 8), std::string("\x89HDF\r\n\x1a\n", 8)) << files[k];
    Dataset one = ReadDataset(files[k]);
    if (k == 0) {
      back.hardware = one.hardware;
      back.description = one.description;
    }
    back.points.push_back(std::move(one.points[0]));
  }
  EXPECT_EQ(back.hardware, ds.hardware);
  EXPECT_EQ(back.description, ds.description);
  ASSERT_EQ(back.points.size(), ds.points.size());
  for (size_t k = 0; k < ds.points.size(); ++k) {
    const auto& g = back.points[k];
    const auto& w = ds.points[k];
    EXPECT_EQ(g.id, w.id);
    EXPECT_EQ(g.output_speed_rpm, w.output_speed_rpm);
    EXPECT_EQ(g.mean_torque_Nm, w.mean_torque_Nm);
    EXPECT_EQ(g.dynamic_torque_Nm, w.dynamic_torque_Nm);
    EXPECT_EQ(g.clutch, w.clutch);
    EXPECT_EQ(g.input_speed_rpm, w.input_speed_rpm);
    EXPECT_EQ(g.speed_ratio, w.speed_ratio);
    EXPECT_EQ(g.excitation, w.excitation);
    EXPECT_EQ(g.label, w.label);
    EXPECT_EQ(g.processing, w.processing);
    EXPECT_EQ(g.frequency_Hz, w.frequency_Hz);
    EXPECT_EQ(g.ttfrf, w.ttfrf);
    EXPECT_EQ(g.phase_deg, w.phase_deg);
    EXPECT_EQ(g.coherence, w.coherence);
    EXPECT_EQ(g.speed_frf, w.speed_frf);
    EXPECT_EQ(g.record, w.record);
    EXPECT_EQ(g.tone_phase_deg, w.tone_phase_deg);
  }
  fs::remove_all(dir);
}

std::vector<std::string> Shipped() {
  std::vector<std::string> v;
  for (const auto& e : fs::directory_iterator(std::string(TTFIT_SOURCE_DIR) + "/datasets")) {
    if (e.path().extension() == ".h5") v.push_back(e.path().stem().string());
  }
  std::sort(v.begin(), v.end());
  return v;
}

INSTANTIATE_TEST_SUITE_P(Datasets, ShippedMat, ::testing::ValuesIn(Shipped()), [](const auto& info) { return info.param; });

TEST(MatExport, RawRecordsAreRefusedAndNothingIsLeftBehind) {
  Dataset ds = ReadDataset(std::string(TTFIT_SOURCE_DIR) + "/datasets/one_stage_td_locked.h5");
  const fs::path dir = fs::temp_directory_path() / ("ttfit_mat_" + std::to_string(::getpid()) + "_records");
  fs::remove_all(dir);
  fs::create_directories(dir);
  bool has_records = false;
  for (const auto& p : ds.points) has_records = has_records || !p.records.empty();
  if (!has_records) {
    RawRecord r;
    r.name = "1";
    r.fs_Hz = 1024;
    r.tones_Hz = {10};
    r.t_in_Nm = r.t_out_Nm = std::vector<double>(1024, 1.0);
    ds.points.back().records.push_back(r);
  }
  try {
    (void)ExportMat(ds, (dir / "c.mat").string());
    FAIL() << "raw records were written";
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("holds raw records"), std::string::npos) << e.what();
  }
  EXPECT_TRUE(fs::is_empty(dir));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace ttfit::data
