#include "omni/core/thread_pool.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <stdexcept>

#include "omni/core/progress.hpp"

namespace omni {
namespace {

TEST(ThreadPool, CoversRangeExactlyOnce) {
  ThreadPool pool(3);
  for (std::size_t n : {1u, 2u, 7u, 1000u}) {
    std::vector<std::atomic<int>> hits(n);
    pool.parallel_for(0, n, [&](std::size_t b, std::size_t e) {
      for (std::size_t i = b; i < e; ++i) hits[i]++;
    }, 5);
    for (auto& h : hits) EXPECT_EQ(h.load(), 1);
  }
}

TEST(ThreadPool, RethrowsWorkerException) {
  ThreadPool pool(2);
  EXPECT_THROW(pool.parallel_for(0, 10, [](std::size_t b, std::size_t) {
    if (b > 0) throw std::runtime_error("boom");
  }), std::runtime_error);
  int sum = 0;  // still usable afterwards
  pool.parallel_for(0, 4, [&](std::size_t b, std::size_t e) { sum += int(e - b); }, 1);
  EXPECT_EQ(sum, 4);
}

TEST(Progress, SilentWhenNotATerminalOrQuiet) {
  Progress::set_terminal_override(0);
  Progress p("x", 10);
  EXPECT_FALSE(p.enabled());
  p.step(3);
  EXPECT_EQ(p.done(), 3u);
  Progress::set_terminal_override(1);
  EXPECT_TRUE(Progress("y", 1).enabled());
  EXPECT_FALSE(Progress("z", 1, /*quiet=*/true).enabled());
  Progress::set_terminal_override(-1);
}

}  // namespace
}  // namespace omni
