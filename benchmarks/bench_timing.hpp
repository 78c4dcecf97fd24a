// The benchmarks' shared stopwatch: wall time per call of f averaged over reps calls, and a
// Stopwatch for one long run.
#pragma once

#include <chrono>

namespace ttfit::bench {

template <class F>
double TimeIt(int reps, F&& f) {
  const auto t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < reps; ++i) f();
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() / reps;
}

// Seconds since construction.
class Stopwatch {
 public:
  double Seconds() const { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count(); }

 private:
  std::chrono::steady_clock::time_point t0_ = std::chrono::steady_clock::now();
};

}  // namespace ttfit::bench
