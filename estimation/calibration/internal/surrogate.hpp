// Internal to estimation/calibration: the surrogate steps of method: surrogate (surrogate.cpp).
#pragma once

#include "estimation/calibration/calibration.hpp"
#include "estimation/calibration/internal/run_context.hpp"

#include <vector>

namespace ttfit::calibration::internal {

// Time mode, method surrogate (output space mapping): the linear describing-function model,
// corrected by the virtual test's residuals at the current point, is fitted in full with LM
// (milliseconds per evaluation); the virtual test at its optimum is the next point. A step that
// does not lower the time-domain cost is halved (at most three times), then taken from fits
// pulled towards the current point (a trust region); when neither lowers it, or a step lowers
// it by less than kTimeCostTolerance (the mapping's end, or a plateau of its own), LM on the
// time-domain residuals finishes the fit and decides convergence. The fixed point is where
// the linear model's Jacobian is orthogonal to the time-domain residuals, as for LM with
// jacobian: linear, but each step costs one virtual test per point instead of an LM iteration's
// trial steps.
StartResult SolveSurrogate(const Problem& p, RunContext& ctx, std::vector<double> u, int start, int nstarts);

}  // namespace ttfit::calibration::internal
