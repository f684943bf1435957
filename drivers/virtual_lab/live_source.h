// The virtual lab as a live source for `serve --demo`: a synthetic subject walking, squatting
// and jumping in a loop (or the motions given), streamed in real time at the take's rate
// (unlabeled points with a few ghosts and occlusions, noisy plates).
#pragma once

#include <atomic>
#include <chrono>
#include <string>
#include <utility>
#include <vector>

#include "drivers/virtual_lab/virtual_lab.h"
#include "server/pipeline/frame_source.h"

namespace myolive::vlab {

// Motions and their durations (s), in the order they loop.
using DemoMotions = std::vector<std::pair<std::string, double>>;
// Walking 28 s, squatting 10 s, jumping 10 s. The gait crosses the two plates once per pass;
// the squat and the jump stand on them.
DemoMotions DefaultDemoMotions();

// Frame f of a take as a source streams it: the cameras' points (the take's marker columns),
// the plates' samples and the ground's velocity, at the take's time.
pipeline::SourceFrame SourceFrameOf(const Take& take, int f);

class LiveSource : public pipeline::FrameSource {
 public:
  // Generates the takes now (a few hundred milliseconds).
  LiveSource(const biomech::Model& reference, uint64_t seed = 1, const DemoMotions& motions = DefaultDemoMotions());
  std::string name() const override { return name_; }
  double rate() const override { return rate_; }
  bool Next(pipeline::SourceFrame* frame) override;
  void Stop() override { stop_ = true; }
  // One loop of the motions, unpaced (times from 0).
  const std::vector<pipeline::SourceFrame>& frames() const { return frames_; }

 private:
  std::string name_;
  std::vector<pipeline::SourceFrame> frames_;
  double rate_ = 100;
  size_t next_ = 0;
  uint64_t count_ = 0;
  std::chrono::steady_clock::time_point start_;
  std::atomic<bool> stop_{false};
};

}  // namespace myolive::vlab
