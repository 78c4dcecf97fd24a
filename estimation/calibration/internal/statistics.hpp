// Internal to estimation/calibration: the statistics of a fit at its optimum (statistics.cpp).
#pragma once

#include "estimation/calibration/calibration.hpp"

#include <vector>

namespace ttfit::calibration::internal {

// At the scaled optimum u (fr.value_si, fr.full_params_si, fr.cost set): the model TTFRF of
// every point once (in parallel; in time mode a virtual test per point), residuals, rss, AIC and
// BIC, rms dB errors and modal rows, bound warnings, and the covariance (standard errors,
// correlations, identifiability warnings) from the SVD of the scaled Jacobian
// (ChooseJacobian's kStatistics). A failed evaluation is recorded in the Problem and leaves
// NaN standard errors with a warning.
void ComputeStatistics(const Problem& p, const std::vector<double>& u, FitResult& fr);

}  // namespace ttfit::calibration::internal
