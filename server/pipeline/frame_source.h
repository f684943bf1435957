// What a source of camera and plate frames is to the pipeline: the input frame, the source's
// own status, and the interface the drivers (NatNet, AMTI, replay, virtual lab) implement.
#pragma once

#include <Eigen/Core>
#include <chrono>
#include <cstdint>
#include <string>
#include <vector>

#include "server/biomech/force_plates.h"

namespace myolive::pipeline {

struct SourceFrame {
  double time = 0;  // s, the source's clock
  std::chrono::steady_clock::time_point arrival;
  Eigen::Matrix3Xd points;
  std::vector<biomech::PlateSample> plates;
  // The ground's velocity under the feet (m/s, lab axes): a treadmill's belts; zero: the floor.
  Eigen::Vector3d ground_velocity = Eigen::Vector3d::Zero();
};

// What a source reports of itself (thread-safe to read while it runs).
struct SourceStatus {
  bool connected = true;
  double rate = 0;          // Hz, measured over the last second of frames
  uint64_t frames = 0, drops = 0, errors = 0;
  std::string last_error;
};

// A source of frames. Next() blocks until the next frame is due (a replay paces itself, a
// device waits for data) and returns false at the end or when asked to stop.
class FrameSource {
 public:
  virtual ~FrameSource() = default;
  virtual SourceStatus status() const { return {}; }
  virtual std::string name() const = 0;
  virtual double rate() const = 0;
  virtual bool Next(SourceFrame* frame) = 0;
  virtual void Stop() = 0;
};

}  // namespace myolive::pipeline
