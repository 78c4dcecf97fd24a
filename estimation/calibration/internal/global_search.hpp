// Internal to estimation/calibration: the NLopt global search before the LM starts
// (global_search.cpp).
#pragma once

#include "estimation/calibration/calibration.hpp"
#include "estimation/calibration/internal/run_context.hpp"

#include <nlopt.h>

#include <string>
#include <vector>

namespace ttfit::calibration::internal {

// "NLOPT_MAXEVAL_REACHED" for NLOPT_MAXEVAL_REACHED.
std::string NloptResultName(nlopt_result r);

struct GlobalResult {
  std::vector<double> x;
  nlopt_result result = NLOPT_FAILURE;
  double cost = 0;
};

// solver.global's algorithm from the initial values within the bounds (seeded); a failed
// search leaves the initial values as x. Throws std::runtime_error when NLopt cannot be set up.
GlobalResult GlobalSearch(const Problem& p, RunContext& ctx);

}  // namespace ttfit::calibration::internal
