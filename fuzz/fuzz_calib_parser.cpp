// libFuzzer target: the CALIB parser on arbitrary YAML text (paths resolve against the shipped
// one_stage_td_locked campaign, so a mutated CALIB can still name real files).
#include "estimation/calibration/calibration.hpp"
#include "fuzz/fuzz_target.hpp"

#include <cstdint>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  ttfit::fuzz::Run([&] {
    (void)ttfit::calibration::ParseCalibConfig(text, "fuzz_calib.yaml", TTFIT_SOURCE_DIR "/configs/campaigns/one_stage_td_locked");
  });
  return 0;
}
