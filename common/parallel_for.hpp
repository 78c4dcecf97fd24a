// One work queue over threads: ParallelFor(n, threads, body) runs body for the items 0..n-1 on
// min(threads, n) workers (the caller's thread is worker 0; one worker: a plain serial loop on
// the caller's thread, no thread started) and returns when every started item has finished.
//
// One error policy:
//  - body returns void, or bool: false cancels the items not yet started (ParallelFor then
//    returns false); items already running finish.
//  - the first exception a body throws cancels the items not yet started as well, and is
//    rethrown on the caller's thread once every worker has stopped, with its item:
//    std::invalid_argument and std::runtime_error (and their subclasses) come back as
//    ParallelItemError<std::invalid_argument> / <std::runtime_error>, same category and same
//    what() (so the CLI's exit codes and the pinned messages do not change), carrying item()
//    and the original exception (std::nested_exception::rethrow_nested()); any other exception
//    is rethrown unchanged. Later exceptions of other items are dropped.
// body may take (std::size_t item) or (std::size_t item, int worker); `worker` in
// [0, min(threads, n)) lets a body keep per-thread state (e.g. a simulator reused across items).
#pragma once

#include <cstddef>
#include <exception>
#include <functional>
#include <stdexcept>
#include <type_traits>

namespace ttfit {

// Which item a rethrown task exception came from; the original is the nested exception.
class ParallelItemFailure : public std::nested_exception {
 public:
  explicit ParallelItemFailure(std::size_t item) : item_(item) {}
  std::size_t item() const { return item_; }

 private:
  std::size_t item_;
};

// The rethrown exception: E's category and message, plus the item (ParallelItemFailure).
template <class E>
class ParallelItemError final : public E, public ParallelItemFailure {
 public:
  ParallelItemError(const E& original, std::size_t item) : E(original), ParallelItemFailure(item) {}
};

namespace detail {
bool ParallelForImpl(std::size_t n, int threads, const std::function<bool(std::size_t, int)>& body);
}  // namespace detail

// Returns true when every item ran, false when a body returned false (the rest was cancelled).
template <class Body>
bool ParallelFor(std::size_t n, int threads, Body&& body) {
  return detail::ParallelForImpl(n, threads, [&body](std::size_t i, int worker) -> bool {
    if constexpr (std::is_invocable_v<Body&, std::size_t, int>) {
      if constexpr (std::is_same_v<std::invoke_result_t<Body&, std::size_t, int>, bool>) {
        return body(i, worker);
      } else {
        body(i, worker);
        return true;
      }
    } else {
      (void)worker;
      if constexpr (std::is_same_v<std::invoke_result_t<Body&, std::size_t>, bool>) {
        return body(i);
      } else {
        body(i);
        return true;
      }
    }
  });
}

}  // namespace ttfit
