// Every shipped calibration setup, configs/campaigns/*/calibrate*.yaml, sorted: the cases of the
// tests that must cover every shipped campaign (fitted model files, reports). ShippedCalibs: those
// of one model and one dataset; ShippedJointCalibs: the joint calibrations across builds (a
// `builds:` key), covered by tests/estimation/calibration/joint_calibration_test.cpp.
#pragma once

#include "estimation/calibration/calibration.hpp"

#include <algorithm>
#include <filesystem>
#include <string>
#include <vector>

namespace ttfit::testing {

inline std::vector<std::string> ShippedCalibFiles(bool joint) {
  namespace fs = std::filesystem;
  std::vector<std::string> out;
  for (const auto& d : fs::directory_iterator(fs::path(TTFIT_SOURCE_DIR) / "configs/campaigns")) {
    if (!d.is_directory()) continue;
    for (const auto& f : fs::directory_iterator(d.path())) {
      const std::string name = f.path().filename().string();
      if (name.rfind("calibrate", 0) != 0 || f.path().extension() != ".yaml") continue;
      if (calibration::LoadCalibConfig(f.path().string()).builds.empty() != joint) out.push_back(f.path().string());
    }
  }
  std::sort(out.begin(), out.end());
  return out;
}

inline std::vector<std::string> ShippedCalibs() { return ShippedCalibFiles(false); }
inline std::vector<std::string> ShippedJointCalibs() { return ShippedCalibFiles(true); }

}  // namespace ttfit::testing
