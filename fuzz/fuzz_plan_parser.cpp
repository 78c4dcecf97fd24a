// libFuzzer target: the test-plan parser on arbitrary YAML text.
#include "estimation/signal/test_plan.hpp"
#include "fuzz/fuzz_target.hpp"

#include <cstdint>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  ttfit::fuzz::Run([&] { (void)ttfit::signal::ParseTestPlan(text, "fuzz_plan.yaml"); });
  return 0;
}
