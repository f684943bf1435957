// The causal real-time pipeline run frame by frame over recorded (or synthetic) data: what
// `process` and `bench` share.
#pragma once

#include <Eigen/Core>
#include <functional>
#include <string>
#include <vector>

#include "myolive/v1/summary.pb.h"
#include "server/biomech/force_plates.h"
#include "server/pipeline/tracker.h"

namespace myolive::app {

// One input frame: points (3 × n; labeled: the protocol's markers in order) and plate samples.
struct InputFrame {
  double time = 0;
  Eigen::Matrix3Xd points;
  std::vector<biomech::PlateSample> plates;
};

struct OfflineOutput {
  std::vector<double> time;  // tracked frames only
  Eigen::MatrixXd z, zd, zdd, T;
  Eigen::MatrixXd feet;  // per tracked frame, per foot: force (3), moment about its CoG (3)
  Eigen::MatrixXd activations;  // per tracked frame: F/F⁰ per muscle
  Eigen::MatrixXd reactions;    // per tracked frame: force (3), moment (3) per reaction joint
  Eigen::MatrixXd clinical;     // per tracked frame: biomech::ClinicalNames (empty: no segments)
  v1::ProcessSummary summary;
  std::string failure;  // the last failed initialization's reason (tracker.last_failure())
};

// Runs the tracker over every frame; `labeled` as in Tracker::Step. `calibrated` skips scaling.
OfflineOutput RunOffline(const biomech::Model& reference, const pipeline::TrackerOptions& options,
                         const std::vector<InputFrame>& frames, bool labeled,
                         const biomech::Model* calibrated = nullptr);

v1::StageTiming Timing(std::vector<double> samples);

// The muscle stage's results of one frame into row i of out->activations / out->reactions.
void StoreMuscles(const biomech::MuscleAnalysis& muscles, int i, OfflineOutput* out);

// muscles.sto (activations) and reactions.sto (joint reactions, N and body weights) in dir.
void WriteMuscleFiles(const biomech::Model& model, const OfflineOutput& out, const std::string& dir);

// clinical.sto in dir (when the run has clinical variables): Plug-in Gait's names, units in
// the header, moments in the distal segment's anatomical axes.
void WriteClinicalFile(const OfflineOutput& out, const std::string& dir,
                       biomech::MomentFrame frame = biomech::MomentFrame::kDistal);

std::string ToJson(const google::protobuf::Message& m, bool pretty);

}  // namespace myolive::app
