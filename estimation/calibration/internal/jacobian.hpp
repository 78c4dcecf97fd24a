// Internal to estimation/calibration: which finite-difference Jacobian a stage of a fit uses,
// the one rule (docs/calibration_format.md, "Jacobian" and "method: surrogate").
#pragma once

#include "estimation/calibration/calibration.hpp"

namespace ttfit::calibration::internal {

// Where a Jacobian is needed.
enum class JacobianUse {
  kSolve,       // LM on the mode's residuals (and its active-set bound checks)
  kSurrogate,   // LM on the surrogate: the linear model plus the virtual test's offset
  kStatistics,  // the standard errors at the optimum
};

struct JacobianChoice {
  bool plain = false;         // Ceres' serial central differences of every residual (the solve
                              // with jacobian: plain; its bound checks still use the parallel one)
  bool linear_model = false;  // differences of the describing-function linear model, about its
                              // own residuals (time mode); false: of the mode's model
  bool central = false;       // central differences; false: forward (backward at an upper bound)
};

// kSolve: jacobian: linear in time mode differences the linear model; otherwise the mode's
//   model. Central in time mode on the mode's model, forward otherwise, unless `differences:`.
// kSurrogate: the linear model, forward unless `differences: central`.
// kStatistics: central differences of the mode's model; in time mode with jacobian: linear or
//   method: surrogate of the linear model (as their solves; a time-domain Jacobian would cost
//   2k more virtual tests per point).
JacobianChoice ChooseJacobian(const CalibConfig& config, JacobianUse use);

// fit.json "jacobian_model": "time" when the statistics difference the virtual test, else
// "linear" (always in linear mode).
const char* JacobianModelName(const CalibConfig& config);

}  // namespace ttfit::calibration::internal
