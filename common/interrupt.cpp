#include "common/interrupt.hpp"

#include <atomic>
#include <csignal>
#include <mutex>

namespace ttfit {
namespace {

std::atomic<int> g_signal{0};
static_assert(std::atomic<int>::is_always_lock_free, "the flag is set from a signal handler");
struct sigaction g_old_int {}, g_old_term {};
// Guards alive (several threads may each run a long call, e.g. from the Python module): the
// first installs the handlers and clears the flag, the last restores the handlers it found.
std::mutex g_mutex;
int g_depth = 0;

extern "C" void OnSignal(int sig) { g_signal.store(sig); }

}  // namespace

InterruptGuard::InterruptGuard() {
  const std::lock_guard<std::mutex> lock(g_mutex);
  if (g_depth++ > 0) return;
  g_signal.store(0);
  struct sigaction sa {};
  sa.sa_handler = OnSignal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESETHAND;  // a second signal: the default action
  sigaction(SIGINT, &sa, &g_old_int);
  sigaction(SIGTERM, &sa, &g_old_term);
}

InterruptGuard::~InterruptGuard() {
  const std::lock_guard<std::mutex> lock(g_mutex);
  if (--g_depth > 0) return;
  sigaction(SIGINT, &g_old_int, nullptr);
  sigaction(SIGTERM, &g_old_term, nullptr);
}

int InterruptGuard::Signal() { return g_signal.load(); }

const char* InterruptGuard::SignalName() {
  switch (Signal()) {
    case SIGINT: return "SIGINT";
    case SIGTERM: return "SIGTERM";
    default: return "";
  }
}

}  // namespace ttfit
