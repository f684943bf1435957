// The EKF-D's two-thread schedule (EkfDOptions.threads = 2): one task of the filter runs ahead of
// the caller on a helper thread (ForkJoin) in three parts — `first` (the linearization), then
// `second` (Q_k), then, once the caller opens the gate, `after_gate` (the work that needs the
// prediction's go-ahead) — or stops at the gate when cancelled. The caller waits for `first`
// alone where it needs F, and joins the whole task before it touches what the task writes.
// No allocation and no lock after construction.
#pragma once

#include <atomic>
#include <memory>

#include "server/biomech/fork_join.h"

namespace myolive::biomech {

class EkfDSchedule {
 public:
  struct Task {
    void (*first)(void*) = nullptr;
    void (*second)(void*) = nullptr;
    void (*after_gate)(void*) = nullptr;
    void* self = nullptr;
  };
  explicit EkfDSchedule(bool two_threads);  // false: nothing runs ahead, no helper thread
  bool two_threads() const { return helper_ != nullptr; }
  bool ahead() const { return ahead_; }  // a task launched and not joined yet

  void Launch(const Task& task);  // requires two_threads() and !ahead()
  void AwaitFirst() const;        // spins until the task's `first` has run
  void OpenGate();                // lets the task's `after_gate` run
  void Finish();                  // after OpenGate: joins the task
  void Cancel();                  // if ahead: the task stops at the gate; joins it
  void Wake();                    // gets the helper spinning for a Launch to come

 private:
  static constexpr int kGateClosed = 0, kGateOpen = 1, kGateCancelled = 2;
  static void Run(void* schedule);
  void SetGate(int gate);

  std::unique_ptr<ForkJoin> helper_;
  Task task_;
  bool ahead_ = false;
  std::atomic<bool> first_done_{false};
  std::atomic<int> gate_{kGateClosed};
};

}  // namespace myolive::biomech
