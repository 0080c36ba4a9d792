#include "fge/core/parallel.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <stdexcept>
#include <thread>

#include "fge/core/error.h"

namespace fge {
namespace {

TEST(ParallelFor, EveryItemOnceWorkersInRange) {
  for (int threads : {1, 2, 3, 8}) {
    std::vector<int> hits(1000, 0);
    std::atomic<int> bad_worker{0};
    const int workers = std::min(threads, 1000);
    parallel_for(1000, threads, [&](int i, int w) {
      ++hits[i];
      if (w < 0 || w >= workers) ++bad_worker;
    });
    for (int h : hits) ASSERT_EQ(h, 1);
    EXPECT_EQ(bad_worker.load(), 0);
  }
}

TEST(ParallelFor, FirstExceptionReachesTheCallerFromAnyThread) {
  // Items after the failing one wait until it has thrown and then take 1 ms each: the remaining
  // 9,962 items would need seconds, while the failing worker needs microseconds to stop the loop.
  // So the bound below holds however the threads are scheduled, short of a multi-second stall.
  for (int threads : {1, 2, 4}) {
    std::atomic<int> started{0};
    std::atomic<bool> thrown{false};
    try {
      parallel_for(10000, threads, [&](int i, int) {
        ++started;
        if (i == 37) {
          thrown = true;
          throw Error("item 37", "broken");
        }
        if (i > 37) {
          while (!thrown) std::this_thread::yield();
          std::this_thread::sleep_for(std::chrono::milliseconds(1));
        }
      });
      FAIL() << "no exception";
    } catch (const Error& e) {
      EXPECT_STREQ(e.what(), "item 37: broken");
    }
    if (threads == 1) {
      EXPECT_EQ(started.load(), 38) << "one thread: nothing may start after the failing item";
    } else {
      EXPECT_LT(started.load(), 1000) << "items kept starting after the failure";
    }
  }
}

TEST(ParallelFor, NothingToDo) {
  int calls = 0;
  parallel_for(0, 4, [&](int, int) { ++calls; });
  parallel_for(-3, 4, [&](int, int) { ++calls; });
  EXPECT_EQ(calls, 0);
  EXPECT_GE(resolve_threads(0), 1);
  EXPECT_EQ(resolve_threads(3), 3);
}

}  // namespace
}  // namespace fge
