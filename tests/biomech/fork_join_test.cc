// The fork–join helper: every task runs exactly once, on the helper or (when it has not started
// the task by the Join) on the caller, with its writes visible after Join; Wake ahead of a Fork.
#include "server/biomech/fork_join.h"

#include <gtest/gtest.h>

#include <chrono>
#include <thread>

namespace myolive::biomech {
namespace {

struct Work {
  long runs = 0;
  long sum = 0;
  int value = 0;
};

void Add(void* p) {
  auto* w = static_cast<Work*>(p);
  ++w->runs;
  w->sum += w->value;
}

TEST(ForkJoin, EveryTaskRunsOnceAndItsWritesAreSeenAfterJoin) {
  ForkJoin pool;
  Work w;
  long expected = 0, on_helper = 0;
  for (int i = 0; i < 20000; ++i) {
    if (i % 3 == 0) pool.Wake();
    w.value = i;
    expected += i;
    pool.Fork(&Add, &w);
    if (i % 1000 == 999) std::this_thread::sleep_for(std::chrono::milliseconds(1));  // the helper sleeps
    on_helper += pool.Join();
    ASSERT_EQ(w.runs, i + 1);
  }
  EXPECT_EQ(w.sum, expected);
  std::printf("20000 tasks: %ld on the helper, %ld on the caller\n", on_helper, 20000 - on_helper);
}

TEST(ForkJoin, JoinRunsTheTaskItselfWhenTheHelperSleeps) {
  ForkJoin pool;
  Work w;
  std::this_thread::sleep_for(std::chrono::milliseconds(5));  // past the helper's spin: asleep
  int on_caller = 0;
  for (int i = 0; i < 50; ++i) {
    w.value = 1;
    pool.Fork(&Add, &w);
    on_caller += !pool.Join();  // immediately: the helper is usually still waking
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  EXPECT_EQ(w.runs, 50);
  EXPECT_GT(on_caller, 0);
}

}  // namespace
}  // namespace myolive::biomech
