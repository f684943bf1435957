#include "drivers/virtual_lab/live_source.h"

#include <thread>

namespace myolive::vlab {

DemoMotions DefaultDemoMotions() { return {{"gait", 28.0}, {"squat", 10.0}, {"jump", 10.0}, {"treadmill", 20.0}}; }

pipeline::SourceFrame SourceFrameOf(const Take& take, int f) {
  pipeline::SourceFrame sf;
  sf.time = take.time[f];
  sf.points.resize(3, take.markers.num_markers());
  for (int c = 0; c < sf.points.cols(); ++c) sf.points.col(c) = take.markers.xyz.row(f).segment<3>(3 * c).transpose();
  sf.plates = PlateSamples(take.plates, f);
  sf.ground_velocity = take.ground_velocity.row(f).transpose();
  return sf;
}

LiveSource::LiveSource(const biomech::Model& reference, uint64_t seed, const DemoMotions& motions) {
  double t0 = 0;
  name_ = "virtual lab (";
  for (const auto& [motion, duration] : motions) {
    name_ += (name_.back() == '(' ? "" : ", ") + motion;
    SynthOptions o;
    o.motion = motion;
    o.duration = duration;
    o.seed = seed;  // one subject (the seed draws its height and proportions) for every motion
    o.unlabeled = true;
    o.ghosts = 2;
    o.occlusion = 0.02;
    const Take take = GenerateTake(reference, o);
    rate_ = o.rate;
    for (int f = 0; f < take.num_frames(); ++f) {
      frames_.push_back(SourceFrameOf(take, f));
      frames_.back().time += t0;
    }
    t0 = frames_.back().time + 1.0 / rate_;
  }
  name_ += ")";
}

bool LiveSource::Next(pipeline::SourceFrame* frame) {
  if (count_ == 0) start_ = std::chrono::steady_clock::now();
  const auto due = start_ + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                std::chrono::duration<double>(count_ / rate_));
  // Sleep in short steps so that Stop() is honoured promptly.
  while (!stop_ && std::chrono::steady_clock::now() < due)
    std::this_thread::sleep_until(std::min(due, std::chrono::steady_clock::now() +
                                                    std::chrono::milliseconds(50)));
  if (stop_) return false;
  const double loop = frames_.back().time + 1.0 / rate_;
  *frame = frames_[next_];
  frame->time += loop * static_cast<double>(count_ / frames_.size());
  next_ = (next_ + 1) % frames_.size();
  ++count_;
  return true;
}

}  // namespace myolive::vlab
