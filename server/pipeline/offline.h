// The causal real-time pipeline run frame by frame over recorded (or synthetic) data, through
// the same per-frame chain as the live runtime (frame_loop.h): what `process` and `bench` share.
#pragma once

#include <Eigen/Core>
#include <functional>
#include <string>
#include <vector>

#include "myolive/v1/live.pb.h"
#include "myolive/v1/summary.pb.h"
#include "server/pipeline/frame_loop.h"

namespace myolive::pipeline {

struct OfflineOutput {
  std::vector<double> time;  // tracked frames only
  Eigen::MatrixXd z, zd, zdd, T;
  Eigen::MatrixXd feet;  // per tracked frame, per foot: force (3), moment about its CoG (3)
  Eigen::MatrixXd feet_estimated;  // per tracked frame, per foot: 1 where the EKF-D estimated it, else 0
  Eigen::MatrixXd activations;  // per tracked frame: F/F⁰ per muscle
  Eigen::MatrixXd reactions;    // per tracked frame: force (3), moment (3) per reaction joint
  Eigen::MatrixXd clinical;     // per tracked frame: biomech::ClinicalNames (empty: no segments)
  std::vector<biomech::GaitEvent> events;  // in the order found
  std::vector<v1::GaitStride> strides;  // complete strides as the frames carry them, in order
  // The plausible ones' normalised cycles (GaitStride.implausible empty), with each one's index
  // in `strides`.
  std::vector<biomech::GaitCycles::Cycle> cycles;
  std::vector<int> cycle_stride;
  v1::ProcessSummary summary;
  std::string failure;  // the last failed initialization's reason (tracker.last_failure())
};

// Runs the chain over every frame (points 3 × n; labeled: the protocol's markers in order, as
// in Tracker::Step). `calibrated` skips scaling. `on_frame`: each frame as the live stream has
// it (numbered from 0).
OfflineOutput RunOffline(const biomech::Model& reference, const TrackerOptions& options,
                         const std::vector<SourceFrame>& frames, bool labeled,
                         const biomech::Model* calibrated = nullptr,
                         const std::function<void(const v1::Frame&)>& on_frame = {});

v1::StageTiming Timing(std::vector<double> samples);

// The muscle stage's results of one frame into row i of out->activations / out->reactions.
void StoreMuscles(const biomech::MuscleAnalysis& muscles, int i, OfflineOutput* out);

}  // namespace myolive::pipeline
