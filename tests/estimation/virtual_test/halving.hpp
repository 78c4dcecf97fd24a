// What the tolerance-halving test (tolerance_halving_test.cpp) and bench_tolerance_benchmark share:
// the shipped campaigns, a campaign's first record simulated freely from its steady state, a
// free run from a model's initial conditions, and the largest change between two runs in units
// of each signal's range.
#pragma once

#include "estimation/signal/test_plan.hpp"
#include "models/assembly.hpp"
#include "models/model_loader.hpp"
#include "models/simulation/simulator.hpp"
#include "models/units.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

namespace ttfit::halving {

// configs/campaigns/* with a truth.yaml and a plan.yaml, sorted.
inline std::vector<std::filesystem::path> ShippedCampaigns(const std::filesystem::path& source_dir) {
  std::vector<std::filesystem::path> dirs;
  for (const auto& d : std::filesystem::directory_iterator(source_dir / "configs/campaigns"))
    if (std::filesystem::exists(d.path() / "truth.yaml") && std::filesystem::exists(d.path() / "plan.yaml")) dirs.push_back(d.path());
  std::sort(dirs.begin(), dirs.end());
  return dirs;
}

// A campaign's truth at its plan's first point, driven by the first record's excitation from the
// steady state through 1 s, every sensor sampled at the plan's fs.
struct FirstRecord {
  explicit FirstRecord(const std::filesystem::path& dir)
      : model(models::LoadModel((dir / "truth.yaml").string())), plan(signal::LoadTestPlan((dir / "plan.yaml").string())),
        point(plan.points.front()),
        assembly(*model.network, model.parameters.values(),
                 models::OperatingPoint{point.speed_rpm * models::kRpmToRadPerS, point.mean_torque_Nm, point.amplitude_Nm,
                                        point.clutch == "open"}),
        excitation(signal::RecordExcitation(plan, 0, 0)) {
    for (const auto& s : model.network->sensors) sensors.push_back(s.name);
    for (int i = 0; i <= static_cast<int>(plan.fs_Hz); ++i) times.push_back(i / plan.fs_Hz);
  }
  models::SimulationResult Run(const models::SimulationOptions& o) const {
    models::Simulator sim(assembly, o);
    sim.ResetToSteadyState();
    return sim.Run(times, sensors, [this](double x) { return excitation.Evaluate(x); });
  }
  models::Model model;
  signal::TestPlan plan;
  signal::OperatingPoint point;
  models::Assembly assembly;
  signal::MultiSine excitation;
  std::vector<std::string> sensors;
  std::vector<double> times;
};

// Every tolerance halved: rtol, and the absolute ones that override the rule (those of the rule
// follow rtol).
inline models::SimulationOptions Halved(models::SimulationOptions o) {
  o.rtol /= 2, o.atol_angle /= 2, o.atol_speed /= 2, o.atol_state /= 2;
  return o;
}

// The simulator's defaults before the tolerance rule: rtol 1e-7 with 1e-9 rad, 1e-7 rad/s and
// 1e-9 for every element state.
inline models::SimulationOptions OldDefaults(models::SimulationOptions o = {}) {
  o.rtol = 1e-7, o.atol_angle = 1e-9, o.atol_speed = 1e-7, o.atol_state = 1e-9;
  return o;
}

// A free simulation from the model file's initial conditions.
inline models::SimulationResult FreeRun(const models::Assembly& a, const std::vector<double>& times,
                                        const std::vector<std::string>& signals, const models::SimulationOptions& o) {
  models::Simulator sim(a, o);
  sim.ResetToInitialConditions();
  return sim.Run(times, signals, nullptr);
}

// The largest change of any signal between two runs, in units of that signal's range over the
// first; `which` (may be null) receives its name.
inline double WorstRelativeChange(const models::SimulationResult& a, const models::SimulationResult& b, std::string* which) {
  double worst = 0;
  for (size_t k = 0; k < a.values.size(); ++k) {
    const auto [lo, hi] = std::minmax_element(a.values[k].begin(), a.values[k].end());
    const double range = std::max(*hi - *lo, 1e-12 * std::max(std::abs(*hi), 1.0));
    for (size_t i = 0; i < a.values[k].size(); ++i) {
      const double d = std::abs(a.values[k][i] - b.values[k][i]) / range;
      if (d > worst) {
        worst = d;
        if (which) *which = a.names[k];
      }
    }
  }
  return worst;
}

}  // namespace ttfit::halving
