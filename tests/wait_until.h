// Polling with a deadline, for tests that wait on another thread or process: the condition is
// checked every `poll` until it holds or `timeout` has passed (no fixed sleeps that are too
// short on a loaded machine and too long on a quiet one).
#pragma once

#include <chrono>
#include <thread>

namespace myolive::testing {

// True as soon as pred() holds; false if it still does not after `timeout`.
template <class Pred>
bool WaitUntil(Pred pred, std::chrono::milliseconds timeout,
               std::chrono::milliseconds poll = std::chrono::milliseconds(10)) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (!pred()) {
    if (std::chrono::steady_clock::now() >= deadline) return false;
    std::this_thread::sleep_for(poll);
  }
  return true;
}

}  // namespace myolive::testing
