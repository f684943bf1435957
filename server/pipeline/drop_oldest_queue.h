// A bounded queue between threads that keeps the newest items: what the sources hand the
// pipeline through (the runtime's input queue, the NatNet client's).
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <mutex>

namespace myolive::pipeline {

// A push on a full queue drops the oldest (counted).
template <class T>
class DropOldestQueue {
 public:
  explicit DropOldestQueue(size_t capacity) : capacity_(capacity) {}
  void Push(T item) {
    {
      std::lock_guard<std::mutex> lock(mu_);
      if (items_.size() == capacity_) items_.pop_front(), ++dropped_;
      items_.push_back(std::move(item));
    }
    cv_.notify_one();
  }
  // Waits up to `timeout`; false when nothing came or the queue is closed.
  bool Pop(T* out, std::chrono::milliseconds timeout) {
    std::unique_lock<std::mutex> lock(mu_);
    if (!cv_.wait_for(lock, timeout, [&] { return !items_.empty() || closed_; })) return false;
    if (items_.empty()) return false;
    *out = std::move(items_.front());
    items_.pop_front();
    return true;
  }
  void Close() {
    {
      std::lock_guard<std::mutex> lock(mu_);
      closed_ = true;
    }
    cv_.notify_all();
  }
  uint64_t dropped() const {
    std::lock_guard<std::mutex> lock(mu_);
    return dropped_;
  }

 private:
  mutable std::mutex mu_;
  std::condition_variable cv_;
  std::deque<T> items_;
  size_t capacity_;
  uint64_t dropped_ = 0;
  bool closed_ = false;
};

}  // namespace myolive::pipeline
