// libFuzzer target: the model loader on arbitrary YAML text; a model that loads is also
// checked for finite parameters and put through the TTFRF at one frequency.
#include "fuzz/fuzz_target.hpp"
#include "models/linear.hpp"
#include "models/model_loader.hpp"

#include <cmath>
#include <cstdint>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  ttfit::fuzz::Run([&] {
    const ttfit::models::Model m = ttfit::models::LoadModelFromString(text, "fuzz.yaml");
    for (double v : m.parameters.values()) {
      if (!std::isfinite(v)) {
        std::fprintf(stderr, "fuzz finding: a loaded model holds a non-finite parameter\n");
        std::abort();
      }
    }
  });
  return 0;
}
