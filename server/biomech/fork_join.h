// One helper thread for fork–join parallelism inside a frame (the EKF-D). Fork
// hands the helper a task and returns; Join waits for it, or runs the task itself if the helper
// has not started it yet, so a sleeping or preempted-before-start helper never makes the caller
// slower than doing both parts in turn. No allocation and no lock after construction: the helper
// spins for a while after each task or Wake, then sleeps on the state (std::atomic::wait, a
// futex), woken by the next Wake or Fork — tens of µs in a virtual machine, so a caller that
// knows a task is coming wakes it ahead.
#pragma once

#include <atomic>
#include <thread>

namespace myolive::biomech {

class ForkJoin {
 public:
  using Task = void (*)(void*);
  ForkJoin();   // starts the helper
  ~ForkJoin();  // stops and joins it (Join any task first)
  ForkJoin(const ForkJoin&) = delete;
  ForkJoin& operator=(const ForkJoin&) = delete;

  // Gets the helper spinning for a task to come (before the work the task depends on).
  void Wake();
  // At most one task in flight: Fork, then Join before the next Fork. The task must not throw.
  void Fork(Task task, void* arg);
  // Returns true if the helper ran the task, false if the caller did.
  bool Join();
  // The spin-wait hint (for a task that waits on its caller's progress).
  static void Pause() {
#if defined(__x86_64__) || defined(__i386__)
    __builtin_ia32_pause();
#endif
  }
  // Waits until `a` differs from `old` as the helper waits for a task: spinning for a while, then
  // asleep (std::atomic::wait; the writer notifies). Returns the new value.
  static int AwaitChange(const std::atomic<int>& a, int old);

 private:
  enum State : int { kIdle, kWake, kPosted, kRunning, kDone, kStop };
  void Run();
  std::atomic<int> state_{kIdle};
  Task task_ = nullptr;
  void* arg_ = nullptr;
  std::thread thread_;
};

}  // namespace myolive::biomech
