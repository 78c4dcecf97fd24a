// Wall time per call of f, averaged over reps calls (the benchmarks' shared stopwatch).
#pragma once

#include <chrono>

namespace ttfit::bench {

template <class F>
double TimeIt(int reps, F&& f) {
  const auto t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < reps; ++i) f();
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() / reps;
}

}  // namespace ttfit::bench
