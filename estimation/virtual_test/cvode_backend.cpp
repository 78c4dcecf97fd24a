// The production back end of the virtual test: models::Simulator (CVODE BDF, or fixed-step RK4
// for non-stiff rigs under Integrator::Auto, the record default). Kept in its own
// object file; CvodeSimulatorFactory() is what the CLI passes to the virtual test.
#include "estimation/virtual_test/virtual_test.hpp"

#include "models/simulation/simulator.hpp"

namespace ttfit::estimation {
namespace {

// Records of a virtual test are forced responses sampled at fs: unless the caller chose an
// integrator, use Auto (fixed-step RK4 when the rig is non-stiff at the sampling rate, CVODE
// BDF otherwise). See docs/virtual_test.md ("Integrator").
models::SimulationOptions RecordOptions(models::SimulationOptions o) {
  if (o.integrator == models::Integrator::Default) o.integrator = models::Integrator::Auto;
  return o;
}

class CvodeRecordSimulator final : public RecordSimulator {
 public:
  CvodeRecordSimulator(const models::Assembly& a, const models::SimulationOptions& o) : sim_(a, RecordOptions(o)) {}
  void ResetToSteadyState() override { sim_.ResetToSteadyState(); }
  models::SimulationResult Run(std::span<const double> t, const std::vector<std::string>& s,
                               const std::function<double(double)>& u) override {
    return sim_.Run(t, s, u);
  }
  bool HasState() const override { return true; }
  std::vector<double> State() const override { return sim_.State(); }
  void SetState(std::span<const double> x, double time_s) override { sim_.SetState(x, time_s); }
  bool LastRunAdaptive() const override { return sim_.LastRunAdaptive(); }
  long SetMaxSteps(long max_steps) override {
    const long old = sim_.max_steps();
    if (max_steps > 0) sim_.SetMaxSteps(max_steps);
    return old;
  }

 private:
  models::Simulator sim_;
};

}  // namespace

SimulatorFactory CvodeSimulatorFactory() {
  return [](const models::Assembly& a, const models::SimulationOptions& o) -> std::unique_ptr<RecordSimulator> {
    return std::make_unique<CvodeRecordSimulator>(a, o);
  };
}

}  // namespace ttfit::estimation
