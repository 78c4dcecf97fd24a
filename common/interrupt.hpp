// SIGINT / SIGTERM as a flag a long computation polls (e.g. FitObserver::ShouldStop), so a
// command can stop cleanly, say so and remove its partial output. While an InterruptGuard
// lives, the first SIGINT or SIGTERM only sets the flag; a second one ends the process as usual
// (the handler resets itself). Guards may live on several threads at once: the first installs
// the handlers (and clears the flag), the last restores the ones it found; they share the flag.
#pragma once

namespace ttfit {

class InterruptGuard {
 public:
  InterruptGuard();   // installs the handlers, clears the flag
  ~InterruptGuard();  // restores the previous handlers
  InterruptGuard(const InterruptGuard&) = delete;
  InterruptGuard& operator=(const InterruptGuard&) = delete;

  // Async-signal-safe reads of the flag: the signal received (SIGINT, SIGTERM), 0 = none.
  static int Signal();
  static bool Requested() { return Signal() != 0; }
  static const char* SignalName();  // "SIGINT", "SIGTERM" or ""
};

}  // namespace ttfit
