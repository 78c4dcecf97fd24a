// ParallelFor: the same results as a serial loop, the first exception rethrown on the caller's
// thread with its item and category (message unchanged, original nested), the rest cancelled,
// exceptions of several items (one comes back), a false return cancelling, zero items, one
// thread (the caller's, in order).
#include "common/parallel_for.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <numeric>
#include <set>
#include <string>
#include <thread>
#include <vector>

namespace ttfit {
namespace {

double Work(std::size_t i) { return std::sin(0.1 * static_cast<double>(i)) * static_cast<double>(i * i); }

// Counts the items that start after the cancelling item has fired (thrown or returned false).
// Items that start earlier may run to completion in any number (the other workers are not
// stopped mid-item, and trivial items are fast), so the promise checked is the one ParallelFor
// makes: once the cancel is recorded, no item starts. An item that starts after the fire holds
// its worker for `hold`, far longer than the canceller needs to record the cancel, so each other
// worker starts at most one such item (the one it was already fetching).
struct CancelProbe {
  std::atomic<bool> fired{false};
  std::atomic<int> started_after{0};
  std::chrono::milliseconds hold{200};
  void Enter() {
    if (fired.load()) {
      ++started_after;
      std::this_thread::sleep_for(hold);
    }
  }
};

TEST(ParallelFor, ResultsEqualSerialLoop) {
  const std::size_t n = 1000;
  std::vector<double> serial(n), parallel(n, -1.0);
  for (std::size_t i = 0; i < n; ++i) serial[i] = Work(i);
  for (int threads : {1, 2, 3, 8}) {
    std::fill(parallel.begin(), parallel.end(), -1.0);
    std::atomic<int> calls{0};
    EXPECT_TRUE(ParallelFor(n, threads, [&](std::size_t i) {
      parallel[i] = Work(i);
      ++calls;
    }));
    EXPECT_EQ(calls.load(), static_cast<int>(n)) << threads << " threads";
    EXPECT_EQ(parallel, serial) << threads << " threads";  // bit-identical: each item computed once, alone
  }
}

TEST(ParallelFor, WorkerIndexInRange) {
  const std::size_t n = 200;
  std::vector<int> worker(n, -1);
  ParallelFor(n, 3, [&](std::size_t i, int w) { worker[i] = w; });
  for (int w : worker) {
    EXPECT_GE(w, 0);
    EXPECT_LT(w, 3);
  }
  // fewer items than threads: at most n workers
  std::vector<int> few(2, -1);
  ParallelFor(2, 8, [&](std::size_t i, int w) { few[i] = w; });
  for (int w : few) EXPECT_LT(w, 2);
}

TEST(ParallelFor, FirstExceptionRethrownWithItemAndCategory) {
  for (int threads : {1, 2, 4}) {
    std::atomic<int> ran{0};
    CancelProbe probe;
    try {
      ParallelFor(100, threads, [&](std::size_t i) {
        probe.Enter();
        ++ran;
        if (i == 7) {
          probe.fired = true;
          throw std::invalid_argument("calib.yaml:3: point 7 is bad");
        }
      });
      FAIL() << "no exception";
    } catch (const std::invalid_argument& e) {  // the category is kept (CLI: exit 2)
      EXPECT_STREQ(e.what(), "calib.yaml:3: point 7 is bad");  // the message is unchanged
      const auto* f = dynamic_cast<const ParallelItemFailure*>(&e);
      ASSERT_NE(f, nullptr);
      EXPECT_EQ(f->item(), 7u);
      EXPECT_THROW(f->rethrow_nested(), std::invalid_argument);
    }
    // cancelled: with one thread nothing after item 7 starts; with more, each other worker
    // starts at most the one item it was fetching when item 7 threw
    if (threads == 1) EXPECT_EQ(ran.load(), 8);
    EXPECT_LE(probe.started_after.load(), threads - 1) << threads << " threads";
  }
}

TEST(ParallelFor, RuntimeErrorSubclassKeepsCategoryAndOriginalType) {
  try {
    ParallelFor(10, 2, [&](std::size_t i) {
      if (i == 3) throw std::range_error("out of range at 3");
    });
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "out of range at 3");
    const auto* f = dynamic_cast<const ParallelItemFailure*>(&e);
    ASSERT_NE(f, nullptr);
    EXPECT_EQ(f->item(), 3u);
    EXPECT_THROW(f->rethrow_nested(), std::range_error);  // the original's own type, nested
  }
}

TEST(ParallelFor, OtherExceptionsRethrownUnchanged) {
  struct Custom {
    int code;
  };
  try {
    ParallelFor(5, 2, [&](std::size_t i) {
      if (i == 2) throw Custom{42};
    });
    FAIL() << "no exception";
  } catch (const Custom& c) {
    EXPECT_EQ(c.code, 42);
  }
  EXPECT_THROW(ParallelFor(5, 2, [](std::size_t i) {
                 if (i == 1) throw std::logic_error("logic");
               }),
               std::logic_error);
}

TEST(ParallelFor, SeveralFailingItemsOneExceptionComesBack) {
  // every odd item throws; whichever is caught first comes back, naming its own item
  for (int threads : {1, 2, 4}) {
    try {
      ParallelFor(50, threads, [&](std::size_t i) {
        std::this_thread::sleep_for(std::chrono::microseconds(50));
        if (i % 2 == 1) throw std::runtime_error("item " + std::to_string(i));
      });
      FAIL() << "no exception";
    } catch (const std::runtime_error& e) {
      const auto* f = dynamic_cast<const ParallelItemFailure*>(&e);
      ASSERT_NE(f, nullptr);
      EXPECT_EQ(f->item() % 2, 1u);
      EXPECT_EQ(std::string(e.what()), "item " + std::to_string(f->item()));
      if (threads == 1) {
        EXPECT_EQ(f->item(), 1u);  // serial: the first failing item
      }
    }
  }
}

TEST(ParallelFor, FalseCancelsTheRest) {
  std::atomic<int> ran{0};
  EXPECT_FALSE(ParallelFor(100, 1, [&](std::size_t i) {
    ++ran;
    return i != 4;
  }));
  EXPECT_EQ(ran.load(), 5);  // serial: items 0..4, nothing after
  ran = 0;
  CancelProbe probe;
  EXPECT_FALSE(ParallelFor(100, 3, [&](std::size_t i) {
    probe.Enter();
    ++ran;
    if (i != 4) return true;
    probe.fired = true;
    return false;
  }));
  EXPECT_LE(probe.started_after.load(), 2);  // each other worker: at most the item it was fetching
  EXPECT_TRUE(ParallelFor(10, 3, [](std::size_t) { return true; }));
}

TEST(ParallelFor, ZeroItems) {
  int calls = 0;
  EXPECT_TRUE(ParallelFor(0, 4, [&](std::size_t) { ++calls; }));
  EXPECT_EQ(calls, 0);
}

TEST(ParallelFor, OneThreadIsTheCallersInOrder) {
  const auto caller = std::this_thread::get_id();
  std::vector<std::size_t> order;
  bool same_thread = true;
  for (int threads : {1, 0, -3}) {  // below 1 counts as 1
    order.clear();
    ParallelFor(20, threads, [&](std::size_t i, int w) {
      same_thread = same_thread && std::this_thread::get_id() == caller && w == 0;
      order.push_back(i);  // no lock needed: one thread
    });
    std::vector<std::size_t> expected(20);
    std::iota(expected.begin(), expected.end(), 0);
    EXPECT_EQ(order, expected);
  }
  EXPECT_TRUE(same_thread);
}

}  // namespace
}  // namespace ttfit
