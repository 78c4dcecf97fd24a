// ParallelFor (common/parallel_for.hpp): one atomic counter hands out the items.
#include "common/parallel_for.hpp"

#include <algorithm>
#include <atomic>
#include <mutex>
#include <thread>
#include <vector>

namespace ttfit::detail {
namespace {

// Rethrows `error` (thrown by `item`'s task) with the item attached, keeping its category.
[[noreturn]] void RethrowWithItem(const std::exception_ptr& error, std::size_t item) {
  try {
    std::rethrow_exception(error);
  } catch (const std::invalid_argument& e) {
    throw ParallelItemError<std::invalid_argument>(e, item);
  } catch (const std::runtime_error& e) {
    throw ParallelItemError<std::runtime_error>(e, item);
  }
}

}  // namespace

bool ParallelForImpl(std::size_t n, int threads, const std::function<bool(std::size_t, int)>& body) {
  if (n == 0) return true;
  const int workers = static_cast<int>(std::min<std::size_t>(static_cast<std::size_t>(std::max(1, threads)), n));
  std::atomic<std::size_t> next{0};
  std::atomic<bool> cancelled{false};
  std::mutex mu;
  std::exception_ptr error;
  std::size_t error_item = 0;
  auto work = [&](int worker) {
    while (!cancelled.load()) {
      const std::size_t i = next.fetch_add(1);
      if (i >= n) return;
      try {
        if (!body(i, worker)) cancelled = true;
      } catch (...) {
        std::lock_guard<std::mutex> lock(mu);
        if (!error) {
          error = std::current_exception();
          error_item = i;
        }
        cancelled = true;
      }
    }
  };
  std::vector<std::thread> pool;
  try {
    for (int w = 1; w < workers; ++w) pool.emplace_back(work, w);
  } catch (...) {  // a thread could not be started: stop the others, then report that
    cancelled = true;
    for (auto& t : pool) t.join();
    throw;
  }
  work(0);
  for (auto& t : pool) t.join();
  if (error) RethrowWithItem(error, error_item);
  return !cancelled.load();
}

}  // namespace ttfit::detail
