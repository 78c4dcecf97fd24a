// libFuzzer target: the CSV dataset reader (and its validation) on arbitrary bytes.
#include "estimation/data/dataset.hpp"
#include "fuzz/fuzz_target.hpp"

#include <cstdint>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const std::string path = ttfit::fuzz::ScratchPath(".csv");
  ttfit::fuzz::WriteScratch(path, data, size);
  ttfit::fuzz::Run([&] { (void)ttfit::data::ReadDataset(path); });
  return 0;
}
