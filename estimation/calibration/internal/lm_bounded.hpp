// Internal to estimation/calibration: Ceres LM with bounds inside an active-set loop
// (lm_bounded.cpp), on the mode's residuals or on the surrogate's.
#pragma once

#include "estimation/calibration/calibration.hpp"
#include "estimation/calibration/internal/run_context.hpp"

#include <vector>

namespace ttfit::calibration::internal {

// What one LM solve minimises and how long it may run: the mode's residuals (SolverConfig's
// limits), or the surrogate's (the linear model plus `offset`) as one step of SolveSurrogate.
struct LmRun {
  const std::vector<double>* offset = nullptr;
  int max_iterations = 100;
  bool progress = true;
  double function_tolerance = 1e-10;
  // A surrogate step's trust region: residuals weight * (u - anchor), so the step shrinks
  // towards the corrected linear model's steepest descent as the weight grows.
  const std::vector<double>* anchor = nullptr;
  double anchor_weight = 0;
  // The residuals at the start, already computed (the surrogate's last virtual test): LM
  // starts from them instead of evaluating the start again.
  const std::vector<double>* start_residuals = nullptr;
};

// The mode's own run: SolverConfig's limits, kTimeCostTolerance in time mode.
LmRun ModeRun(const Problem& p);

// Ceres LM with bounds inside an active-set loop: a solve that ends with parameters on their
// bounds is followed by one with those parameters held (a SubsetManifold), and a held
// parameter whose gradient points back into the box is released again. The loop ends when the
// held set no longer changes (first-order optimality on the box).
StartResult SolveLm(const Problem& p, RunContext& ctx, std::vector<double> u, int start, int nstarts, const LmRun& run);

}  // namespace ttfit::calibration::internal
