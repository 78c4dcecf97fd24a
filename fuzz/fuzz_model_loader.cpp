// libFuzzer target: the model loader on arbitrary YAML text. A model that loads must hold finite
// parameters, and the fitted-model writer must put every parameter back: each non-derived
// value is moved by a part in 1e9 and written into the same text; the writer may refuse a
// value with a reason (a default it cannot insert, an alias, an escaped table string), but a
// written text that does not reload to the same values, or a recorded place that does not hold
// the loaded value, is a finding. Last, the linear TTFRF at one frequency (its errors are
// one-line messages too).
#include "fuzz/fuzz_target.hpp"
#include "models/assembly.hpp"
#include "models/linear.hpp"
#include "models/model_loader.hpp"
#include "models/model_writer.hpp"

#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

namespace {

bool WriterInconsistent(const std::string& msg) {
  if (msg.find("outside the accepted") != std::string::npos) return false;  // a value at a range limit
  for (const char* s : {"does not load", "reads back as", "instead of", "position in the text is unknown",
                        "lies beyond the text", "the model loaded"}) {
    if (msg.find(s) != std::string::npos) return true;
  }
  return false;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  ttfit::fuzz::Run([&] {
    const ttfit::models::Model m = ttfit::models::LoadModelFromString(text, "fuzz.yaml");
    std::vector<double> moved = m.parameters.values();
    for (int i = 0; i < m.parameters.size(); ++i) {
      if (!std::isfinite(moved[static_cast<size_t>(i)])) {
        std::fprintf(stderr, "fuzz finding: a loaded model holds a non-finite parameter\n");
        std::abort();
      }
      if (m.parameters.info(i).location.form != ttfit::models::ValueLocation::Form::Derived) {
        moved[static_cast<size_t>(i)] *= 1 + 1e-9;
      }
    }
    try {
      (void)ttfit::models::WriteParameterValues(text, "fuzz.yaml", moved);
    } catch (const std::runtime_error& e) {
      if (WriterInconsistent(e.what())) {
        std::fprintf(stderr, "fuzz finding: the fitted-model writer is inconsistent: %s\n", e.what());
        std::abort();
      }
    }
    const ttfit::models::Assembly a(*m.network, m.parameters.values(), ttfit::models::OperatingPoint{});
    const double f[] = {10.0};
    (void)ttfit::models::ComputeTtfrf(a, f);
  });
  return 0;
}
