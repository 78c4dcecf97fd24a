// Internal to estimation/calibration: the finite-difference Jacobian of a fit (jacobian.cpp):
// which one a stage uses, the one rule (docs/calibration_format.md, "Jacobian" and "method:
// surrogate"), and the parallel finite differences with reuse that compute it.
#pragma once

#include "estimation/calibration/calibration.hpp"
#include "estimation/calibration/internal/run_context.hpp"

#include <ceres/ceres.h>

#include <algorithm>
#include <memory>
#include <vector>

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

// The residual vector at the last point evaluated: Ceres evaluates an accepted candidate twice
// (residuals to test it, then residuals and Jacobian), and each active-set round starts where
// the last ended. A time-mode residual vector is a whole virtual test, so it is computed once.
struct ResidualCache {
  std::vector<double> u, r;
  std::vector<models::MultiToneState> states;  // the points' solved states at u (PointEvaluator)
  std::vector<double> J;                       // the Jacobian at u, once computed (row-major)
  bool Get(const double* x, double* out) const {
    if (u.empty() || !std::equal(u.begin(), u.end(), x)) return false;
    std::copy(r.begin(), r.end(), out);
    return true;
  }
  void Put(const double* x, const double* res, size_t k, size_t n, std::vector<models::MultiToneState> s = {}) {
    u.assign(x, x + k);
    r.assign(res, res + n);
    states = std::move(s);
    J.clear();
  }
};

// Finite-difference Jacobian (central or forward) with reuse: a column only re-evaluates the
// points its parameter affects (table knots touch their neighbours only). All (column, point,
// +/-) evaluations form one work queue (ParallelFor, common/parallel_for.hpp), so a few
// expensive time-mode points keep both cores busy.
class ParallelFdCost final : public ceres::CostFunction {
 public:
  // `central` false: forward differences (one evaluation per affected point and column; the
  // linear evaluator's describing-function fixed point is solved to 1e-10, far below the 1e-6
  // step, so the O(h) truncation error is what remains).
  // `linear`: differences of the describing-function linear model's residuals (time mode's
  // jacobian: linear), about the linear residuals at u.
  // `offset` (the surrogate): residuals are the linear model's plus this vector, and the
  // Jacobian is the linear model's (`linear` is implied).
  // `ctx` (optional): a stop request makes every evaluation fail at once.
  ParallelFdCost(const Problem& p, int threads, bool central, bool linear = false,
                 std::shared_ptr<ResidualCache> cache = nullptr, const std::vector<double>* offset = nullptr,
                 RunContext* ctx = nullptr)
      : p_(p), threads_(std::max(1, threads)), central_(central), linear_(linear || offset), cache_(std::move(cache)),
        offset_(offset), ctx_(ctx) {
    set_num_residuals(p.num_residuals());
    mutable_parameter_block_sizes()->push_back(p.num_parameters());
    lo_ = p.LowerScaled();
    hi_ = p.UpperScaled();
  }

  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

  // J row-major (num_residuals x num_parameters) about the residuals r_mode at u (the linear
  // model's own residuals are computed here when it is the model differenced). `base`
  // (optional, one per point): the states the evaluation at u solved, which every column
  // starts from (PointEvaluator); the linear model's are taken here when it is differenced.
  bool Jacobian(const double* u, const double* r_mode, double* J,
                const std::vector<models::MultiToneState>* base = nullptr) const;

 private:
  const Problem& p_;
  int threads_;
  bool central_, linear_;
  std::shared_ptr<ResidualCache> cache_;
  const std::vector<double>* offset_;
  RunContext* ctx_;
  std::vector<double> lo_, hi_;
};

// The LM solve's finite-difference Jacobian (ChooseJacobian): of the surrogate when
// `offset` is given, else of the mode's residuals.
std::unique_ptr<ParallelFdCost> MakeSolveJacobian(const Problem& p, RunContext& ctx, std::shared_ptr<ResidualCache> cache,
                                                  const std::vector<double>* offset = nullptr);

}  // namespace ttfit::calibration::internal
