// The per-frame chain, written once: the tracker's step (labeling, EKF-K, inverse dynamics,
// EKF-D, muscles, the clinical library) and the frame's encoding (myolive.v1.Frame). The live
// runtime, reprocessing and `process` drive it alike, so the same raw frames give the same
// frames on each path (tests/pipeline/frame_loop_test.cc compares them bit for bit).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <vector>

#include "myolive/v1/live.pb.h"
#include "server/biomech/kinematics.h"
#include "server/biomech/muscles.h"
#include "server/pipeline/frame_source.h"
#include "server/pipeline/tracker.h"

namespace myolive::pipeline {

// Poses, estimated markers and muscle paths of a frame from its coordinates z (kin and mus
// sized for m). The live frames and the recorded ones read back for review are filled alike.
void FillGeometry(const biomech::Model& m, const Eigen::Ref<const Eigen::VectorXd>& z,
                  biomech::KinematicsWorkspace* kin, biomech::MuscleWorkspace* mus, v1::Frame* f);

// What is recorded of an input frame (points and plates as float, NaN: unseen), and back. The
// frame's arrival is not recorded.
void EncodeRawFrame(uint64_t number, const SourceFrame& in, v1::RawFrame* raw);
void DecodeRawFrame(const v1::RawFrame& raw, SourceFrame* in);

class FrameLoop {
 public:
  // `calibrated` (kept by the caller): skip scaling, label the pose only.
  FrameLoop(const biomech::Model& reference, const TrackerOptions& options,
            const biomech::Model* calibrated = nullptr);
  // A new tracker with these options (a subject chosen, a reinitialization).
  void Reset(const TrackerOptions& options, const biomech::Model* calibrated);

  // One input frame through the chain into *out (cleared first). `labeled` as in Tracker::Step.
  // Allocates nothing once *out has been through a few frames (its fields keep their capacity).
  const TrackResult& Step(uint64_t number, const SourceFrame& in, bool labeled, v1::Frame* out);

  const Tracker& tracker() const { return *tracker_; }
  // After a tracked Step: per body, the sum of squared residuals (m²) of its labeled points
  // against the estimated markers, and their count.
  const std::vector<double>& body_residual_ss() const { return body_ss_; }
  const std::vector<int>& body_residual_count() const { return body_n_; }

 private:
  void Encode(const TrackResult& r, const SourceFrame& in, v1::Frame* f);
  const biomech::Model& reference_;
  std::unique_ptr<Tracker> tracker_;
  biomech::KinematicsWorkspace kin_;
  biomech::MuscleWorkspace mus_;
  std::vector<double> body_ss_;
  std::vector<int> body_n_;
};

}  // namespace myolive::pipeline
