// An NLopt optimiser handle for the estimation layer's solvers (the fit's global search, the
// tuner): destroyed with its owner, every set-up call checked (a negative result throws
// std::runtime_error naming the caller's context, the call and NLopt's result).
#pragma once

#include <fmt/format.h>
#include <nlopt.h>

#include <stdexcept>
#include <string>

namespace ttfit::estimation {

inline std::string NloptResultText(nlopt_result r) {
  const char* s = nlopt_result_to_string(r);
  return s ? std::string("NLOPT_") + s : fmt::format("NLOPT_RESULT_{}", static_cast<int>(r));
}

class NloptHandle {
 public:
  // `context` starts every error message ("fit: global search").
  NloptHandle(nlopt_algorithm alg, unsigned n, std::string context) : opt_(nlopt_create(alg, n)), context_(std::move(context)) {
    if (!opt_) throw std::runtime_error(fmt::format("{}: nlopt_create({}, {}) failed", context_, nlopt_algorithm_name(alg), n));
  }
  ~NloptHandle() { nlopt_destroy(opt_); }
  NloptHandle(const NloptHandle&) = delete;
  NloptHandle& operator=(const NloptHandle&) = delete;
  nlopt_opt get() const { return opt_; }
  void Check(nlopt_result r, const char* call) const {
    if (r < 0) throw std::runtime_error(fmt::format("{}: {} failed: {}", context_, call, NloptResultText(r)));
  }

 private:
  nlopt_opt opt_;
  std::string context_;
};

}  // namespace ttfit::estimation
