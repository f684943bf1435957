// A recording replayed as a live camera source for `serve`: markers from a TRC or C3D (with the
// C3D's plates), paced at the recorded rate × speed (0: as fast as the pipeline takes them),
// labels dropped and the point order shuffled every frame (the live pipeline labels on its own),
// optionally in a loop.
#pragma once

#include <atomic>
#include <chrono>
#include <memory>
#include <random>

#include "drivers/replay/c3d_trial.h"
#include "server/pipeline/frame_source.h"

namespace myolive::replay {

struct ReplayOptions {
  double speed = 1;  // × the recorded rate; 0: no pacing
  bool loop = false;
  uint64_t seed = 1;
};

class ReplaySource : public pipeline::FrameSource {
 public:
  // samples: [frame][plate] (may be empty: no plates).
  ReplaySource(std::string name, files::MarkerTable markers,
               std::vector<std::vector<biomech::PlateSample>> samples, ReplayOptions options);
  std::string name() const override { return name_; }
  double rate() const override { return markers_.rate; }
  bool Next(pipeline::SourceFrame* frame) override;
  void Stop() override { stop_ = true; }
  pipeline::SourceStatus status() const override;

 private:
  std::string name_;
  files::MarkerTable markers_;
  std::vector<std::vector<biomech::PlateSample>> samples_;
  ReplayOptions options_;
  std::mt19937_64 rng_;
  std::vector<int> order_;
  size_t next_ = 0;
  uint64_t loops_ = 0;
  std::atomic<uint64_t> frames_{0};
  std::chrono::steady_clock::time_point start_;
  std::atomic<bool> stop_{false};
};

// A .trc (with its plates from `forces`, a MOT for the model's plates, when given) or a .c3d
// (its camera points; its plates replace `model`'s when it has any) as a replay source.
std::unique_ptr<ReplaySource> OpenReplay(const std::string& path, ReplayOptions options,
                                         biomech::Model* model, const std::string& forces = "");

}  // namespace myolive::replay
