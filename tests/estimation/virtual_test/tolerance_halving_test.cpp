// The simulator's default tolerances hold for every state (models/simulation/simulator.hpp,
// "Tolerances"): halving the relative tolerance, and with it every absolute one, moves no
// compared signal by more than 1e-4 of its range, on every shipped campaign's truth model (its
// plan's first point and record, from the steady state through 1 s of the record's excitation,
// every sensor sampled at the plan's fs), on every Modelica reference model (its reference
// signals from the model's initial conditions) and on an elastically mounted gear whose housing
// turns at a few mrad/s in a lightly damped 225 Hz mount mode. If the defaults were too loose for
// some state (a slow housing, a lightly damped mode damped numerically), the halved run would
// move that signal by more: at the old defaults (rtol 1e-7, 1e-9 rad, 1e-7 rad/s) the campaigns'
// sensors moved by up to 1.4e-2 of their range (cpa_pinned_damper's input speed at 600 rpm,
// nearly still at the CPA's notch).
#include "tests/estimation/virtual_test/halving.hpp"
#include "tests/reference/msl/tube.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

namespace ttfit {
namespace {

namespace fs = std::filesystem;
using halving::FreeRun;
using halving::Halved;
using halving::WorstRelativeChange;

TEST(ToleranceHalving, MovesNoShippedCampaignSignalByMoreThan1e4OfItsRange) {
  const auto dirs = halving::ShippedCampaigns(TTFIT_SOURCE_DIR);
  ASSERT_GE(dirs.size(), 10u);
  for (const auto& dir : dirs) {
    const halving::FirstRecord rec(dir);
    models::SimulationOptions o;
    o.integrator = models::Integrator::Bdf;
    std::string which;
    const double worst = WorstRelativeChange(rec.Run(o), rec.Run(Halved(o)), &which);
    std::printf("%-22s %-8s worst change %.2e of its range (%zu sensors, %.0f rpm)\n", dir.filename().c_str(), which.c_str(), worst,
                rec.sensors.size(), rec.point.speed_rpm);
    EXPECT_LT(worst, 1e-4) << dir.filename() << ": " << which;
  }
}

TEST(ToleranceHalving, MovesNoModelicaReferenceSignalByMoreThan1e4OfItsRange) {
  const fs::path root = fs::path(TTFIT_SOURCE_DIR);
  const std::vector<std::pair<std::string, std::string>> cases = {{"msl_first.yaml", "First.csv"},
                                                                   {"msl_backlash.yaml", "Backlash.csv"},
                                                                   {"msl_one_way_clutch.yaml", "OneWayClutch.csv"},
                                                                   {"msl_coupled_clutches.yaml", "CoupledClutches.csv"}};
  for (const auto& [model_file, ref_file] : cases) {
    const models::Model m = models::LoadModel((root / "configs/models" / model_file).string());
    const reference::Csv ref = reference::ReadCsv((root / "tests/reference/msl" / ref_file).string());
    std::vector<double> t = ref.cols[0];
    t.erase(std::unique(t.begin(), t.end()), t.end());
    std::vector<std::string> signals;
    for (size_t k = 1; k < ref.names.size(); ++k) {
      const std::string& n = ref.names[k];
      if (n.find(".start") == std::string::npos && !n.ends_with(".mode")) signals.push_back(n);
    }
    const models::Assembly a(*m.network, m.parameters.values(), models::OperatingPoint{});
    const models::SimulationOptions o;
    std::string which;
    const double worst = WorstRelativeChange(FreeRun(a, t, signals, o), FreeRun(a, t, signals, Halved(o)), &which);
    std::printf("%-26s %-22s worst change %.2e of its range\n", model_file.c_str(), which.c_str(), worst);
    EXPECT_LT(worst, 1e-4) << model_file << ": " << which;
  }
}

TEST(ToleranceHalving, MovesNoSignalOfASlowHousingByMoreThan1e4OfItsRange) {
  // A 10 Nm torque step drives a 3:1 gear whose housing H (5 kg m^2) sits on a stiff, lightly
  // damped mount (1e7 Nm/rad, 50 Nm s/rad: 225 Hz, zeta 0.011); the load turns a viscous brake.
  // The housing's speed swings over ~3e-3 rad/s while the input's reaches ~10 rad/s.
  const models::Model m = models::LoadModelFromString(R"(model: mounted_gear
nodes:
  A: {inertia: 0.02 kg m^2}
  B: {inertia: 0.3 kg m^2}
  H: {inertia: 5 kg m^2}
elements:
  g: {type: gear, between: [A, B], ratio: 3, support: H}
  mount: {type: spring, between: [H, ground], stiffness: 1e7 Nm/rad}
  mount_loss: {type: damper, between: [H, ground], damping: 50 Nm s/rad}
  brake: {type: damper, between: [B, ground], damping: 1 Nm s/rad}
  drive: {type: torque_source, node: A, waveforms: [{type: step, height: 10 Nm, start: 0.1 s}]}
sensors:
  T_mount: {torque_of: mount}
)",
                                                      "mounted_gear.yaml");
  const models::Assembly a(*m.network, m.parameters.values(), models::OperatingPoint{});
  std::vector<double> t;
  for (int i = 0; i <= 2000; ++i) t.push_back(i * 5e-4);
  const std::vector<std::string> signals{"H.phi", "H.w", "A.w", "B.w", "T_mount"};
  const auto run = [&](const models::SimulationOptions& so) { return FreeRun(a, t, signals, so); };
  const models::SimulationOptions o;
  const auto r1 = run(o), r2 = run(Halved(o));
  const auto [lo, hi] = std::minmax_element(r1.values[1].begin(), r1.values[1].end());
  EXPECT_LT(*hi - *lo, 1e-2) << "the housing is meant to be slow";  // what makes the case
  std::string which;
  const double worst = WorstRelativeChange(r1, r2, &which);
  std::printf("mounted gear: %s worst change %.2e of its range (housing speed range %.2e rad/s)\n", which.c_str(), worst,
              *hi - *lo);
  EXPECT_LT(worst, 1e-4) << which;
  // The control: at the old defaults (rtol 1e-7 with 1e-9 rad and 1e-7 rad/s for every state)
  // the same halving moves the housing by 1.0e-2 of its range; the test would see it.
  const models::SimulationOptions old = halving::OldDefaults();
  EXPECT_GT(WorstRelativeChange(run(old), run(Halved(old)), &which), 1e-3) << which;
}

}  // namespace
}  // namespace ttfit

