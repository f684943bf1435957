#include "server/biomech/ekf_d_schedule.h"

namespace myolive::biomech {

EkfDSchedule::EkfDSchedule(bool two_threads) {
  if (two_threads) helper_ = std::make_unique<ForkJoin>();
}

void EkfDSchedule::Run(void* schedule) {
  auto* s = static_cast<EkfDSchedule*>(schedule);
  s->task_.first(s->task_.self);
  s->first_done_.store(true, std::memory_order_release);
  s->task_.second(s->task_.self);
  // Wait for the prediction, or a cancellation.
  if (ForkJoin::AwaitChange(s->gate_, kGateClosed) == kGateOpen) s->task_.after_gate(s->task_.self);
}

void EkfDSchedule::Launch(const Task& task) {
  task_ = task;
  first_done_.store(false, std::memory_order_relaxed);
  gate_.store(kGateClosed, std::memory_order_relaxed);
  helper_->Fork(&Run, this);  // publishes all three
  ahead_ = true;
}

void EkfDSchedule::AwaitFirst() const {
  while (!first_done_.load(std::memory_order_acquire)) ForkJoin::Pause();
}

void EkfDSchedule::SetGate(int gate) {
  gate_.store(gate, std::memory_order_release);
  gate_.notify_one();
}

void EkfDSchedule::OpenGate() { SetGate(kGateOpen); }

void EkfDSchedule::Finish() {
  helper_->Join();
  ahead_ = false;
}

void EkfDSchedule::Cancel() {
  if (!ahead_) return;
  SetGate(kGateCancelled);
  Finish();
}

void EkfDSchedule::Wake() {
  if (helper_) helper_->Wake();
}

}  // namespace myolive::biomech
