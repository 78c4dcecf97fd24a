// The virtual test's records are periodic: a model whose source has waveforms (models/waveform.hpp)
// is refused in one line naming the source, before anything is simulated.
#include "estimation/signal/test_plan.hpp"
#include "estimation/virtual_test/virtual_test.hpp"
#include "models/model_loader.hpp"

#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

namespace ttfit::estimation {
namespace {

// One point, one 10 Hz tone: enough for the refusals, which come before anything is simulated.
signal::TestPlan OnePointPlan() {
  return signal::ParseTestPlan(
      "name: t\nsampling: {fs: 1024 Hz, settle: 1 s, record: 2 s}\nspectral: {df: 0.5 Hz, overlap: 0.5, window: hann}\n"
      "frequencies: [10 Hz]\nexcitation: {tones_per_record: 1, phases: zero}\n"
      "points:\n  - {speed: 1000 rpm, mean_torque: 10 Nm, amplitude: 1 Nm, label: p}\n",
      "plan.yaml");
}

TEST(Waveform, TheVirtualTestRefusesASourceThatIsNotPeriodic) {
  const models::Model model = models::LoadModelFromString(
      "model: ramp_rig\n"
      "nodes:\n  J1: {inertia: 0.05 kg m^2}\n  J2: {inertia: 0.5 kg m^2}\n"
      "elements:\n"
      "  k: {type: spring_damper, between: [J1, J2], stiffness: 1000 Nm/rad, damping: 2 Nm s/rad}\n"
      "  load: {type: torque_source, node: J2, waveforms: [{type: step, height: 5 Nm, start: 1 s}]}\n"
      "  hold: {type: speed_source, node: J2}\n"
      "excitation: {node: J1}\n"
      "sensors:\n  T_k: {torque_of: k}\n"
      "ttfrf: {output: T_k}\n"
      "operating: {speed_node: J2}\n",
      "ramp_rig.yaml");
  const auto plan = OnePointPlan();
  try {
    RunVirtualTest(model, plan);
    ADD_FAILURE() << "a plan ran a model with a step source";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()),
              "plan.yaml: model 'ramp_rig': torque_source 'load' has waveforms (ramps, steps, tables, started sines): a "
              "test plan's records must be periodic; run it with `ttfit simulate` without a plan");
  }
}

}  // namespace
}  // namespace ttfit::estimation
