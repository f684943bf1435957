#include "server/biomech/fork_join.h"

#include <chrono>

namespace myolive::biomech {

namespace {
// How long the helper spins for the next task before it sleeps: longer than a frame's work
// between a Wake and its Fork, far below a live camera's frame interval.
constexpr auto kSpin = std::chrono::microseconds(200);
}  // namespace

ForkJoin::ForkJoin() : thread_([this] { Run(); }) {}

ForkJoin::~ForkJoin() {
  state_.store(kStop, std::memory_order_release);
  state_.notify_one();
  thread_.join();
}

void ForkJoin::Wake() {
  int expected = kIdle;
  if (state_.compare_exchange_strong(expected, kWake, std::memory_order_acq_rel)) state_.notify_one();
}

void ForkJoin::Fork(Task task, void* arg) {
  task_ = task, arg_ = arg;
  state_.store(kPosted, std::memory_order_release);
  state_.notify_one();
}

bool ForkJoin::Join() {
  int expected = kPosted;
  if (state_.compare_exchange_strong(expected, kRunning, std::memory_order_acq_rel)) {
    task_(arg_);  // the helper had not started it
    state_.store(kIdle, std::memory_order_release);
    return false;
  }
  while (state_.load(std::memory_order_acquire) != kDone) Pause();
  state_.store(kIdle, std::memory_order_release);
  return true;
}

int ForkJoin::AwaitChange(const std::atomic<int>& a, int old) {
  const auto until = std::chrono::steady_clock::now() + kSpin;
  int v;
  while ((v = a.load(std::memory_order_acquire)) == old && std::chrono::steady_clock::now() < until) Pause();
  while ((v = a.load(std::memory_order_acquire)) == old) a.wait(old, std::memory_order_acquire);
  return v;
}

void ForkJoin::Run() {
  for (;;) {
    int s = state_.load(std::memory_order_acquire);
    const auto until = std::chrono::steady_clock::now() + kSpin;
    while (s != kPosted && s != kStop && std::chrono::steady_clock::now() < until) {
      Pause();
      s = state_.load(std::memory_order_acquire);
    }
    if (s == kStop) return;
    if (s != kPosted) {  // no task came: sleep, from kIdle so that the next Wake notifies
      if (s == kWake) {
        if (!state_.compare_exchange_strong(s, kIdle, std::memory_order_acq_rel)) continue;  // one came
        s = kIdle;
      }
      state_.wait(s, std::memory_order_acquire);
      continue;
    }
    int expected = kPosted;
    if (state_.compare_exchange_strong(expected, kRunning, std::memory_order_acq_rel)) {
      task_(arg_);
      state_.store(kDone, std::memory_order_release);
    }
  }
}

}  // namespace myolive::biomech
