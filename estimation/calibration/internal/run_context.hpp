// Internal to estimation/calibration: what one RunFit shares with its solvers (solve.cpp,
// lm_bounded.cpp, surrogate.cpp, global_search.cpp, jacobian.cpp).
#pragma once

#include "estimation/calibration/calibration.hpp"

#include <fmt/format.h>

#include <atomic>
#include <limits>
#include <string>
#include <utility>

namespace ttfit::calibration::internal {

// Time mode's stopping rule: relative cost changes below this are the virtual test's
// integration noise.
constexpr double kTimeCostTolerance = 1e-5;

// What one RunFit shares with its solvers: the observer (progress lines, stop requests) and
// whether a stop was requested.
struct RunContext {
  FitObserver* observer = nullptr;
  bool progress = false;  // solver.progress and an observer to tell
  std::atomic<bool> stopped{false};
  // Polls the observer (thread-safe by FitObserver's contract); once true, stays true.
  // Polled inside NLopt's and Ceres' callbacks and on worker threads, so it never throws: an
  // observer whose ShouldStop throws is taken as asking to stop.
  bool Stop() noexcept {
    if (stopped.load()) return true;
    bool stop = false;
    try {
      stop = observer && observer->ShouldStop();
    } catch (...) {
      stop = true;
    }
    if (stop) stopped = true;
    return stopped.load();
  }
  template <typename... A>
  void Line(fmt::format_string<A...> f, A&&... a) {
    if (progress) observer->OnProgress(fmt::format(f, std::forward<A>(a)...));
  }
};

// The message of a failed evaluation, for a start's termination message ("" when none).
inline std::string FailureText(const Problem& p) {
  const auto f = p.first_failure();
  return f ? ": " + f->ToString() : std::string();
}

// A start that cannot begin (LM, surrogate): stopped before it began (`stopped_message`), or the
// model cannot be evaluated at the start; infinite cost, the start values as the result.
inline StartResult FailedStart(const Problem& p, const RunContext& ctx, StartResult r, const char* stopped_message) {
  r.termination = ctx.stopped ? Termination::kUserInterrupt : Termination::kBadStart;
  r.message = ctx.stopped ? std::string(stopped_message) : "the model cannot be evaluated at the start" + FailureText(p);
  r.cost = std::numeric_limits<double>::infinity();
  r.value_si = r.start_si;
  return r;
}

}  // namespace ttfit::calibration::internal
