// libFuzzer target: the HDF5 dataset reader (and its validation) on arbitrary bytes. HDF5
// itself is not built with coverage, so mutations of the seed files (the shipped datasets
// cut to a few points) do most of the work.
#include "estimation/data/dataset.hpp"
#include "fuzz/fuzz_target.hpp"

#include <cstdint>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const std::string path = ttfit::fuzz::ScratchPath(".h5");
  ttfit::fuzz::WriteScratch(path, data, size);
  ttfit::fuzz::Run([&] { (void)ttfit::data::ReadDataset(path); });
  return 0;
}
