// The real-time pipeline runtime: a frame source on its own thread feeds a bounded queue; one
// pipeline thread runs the tracker and serializes each result once; the result goes to a
// publish callback that must not block (the fan-out posts it to the network threads).
#pragma once

#include <Eigen/Core>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "myolive/v1/live.pb.h"
#include "myolive/v1/subject.pb.h"
#include "server/biomech/force_plates.h"
#include "server/pipeline/frame_loop.h"
#include "server/pipeline/drop_oldest_queue.h"
#include "server/pipeline/frame_source.h"

namespace myolive::pipeline {

// SCHED_FIFO at `priority` for the calling thread: true when the system allowed it (root or
// CAP_SYS_NICE / an rtprio limit, e.g. the systemd unit's LimitRTPRIO).
bool RaiseToRealtime(int priority);

class Runtime {
 public:
  // Serialized ServerMessage bytes and the input frame's arrival; called on the pipeline
  // thread, must not block.
  using Publish = std::function<void(std::shared_ptr<const std::string>, std::chrono::steady_clock::time_point)>;
  // The recording hook: every input frame and its serialized result message, on the pipeline
  // thread; must not block (the storage recorder queues them for its own thread).
  using Record = std::function<void(const v1::RawFrame& raw, std::shared_ptr<const std::string> result)>;
  void SetRecord(Record record) { record_ = std::move(record); }  // before Start

  Runtime(const biomech::Model& reference, const TrackerOptions& options,
          std::unique_ptr<FrameSource> source, bool demo);
  ~Runtime();
  void Start(Publish publish);
  void Stop();

  // The serialized Hello: the model for drawing, the subject's scaled one once calibrated (sent
  // again to every client then). Thread-safe.
  std::shared_ptr<const std::string> hello() const {
    std::lock_guard<std::mutex> lock(latest_mu_);
    return hello_;
  }
  v1::Status status() const;
  // The latest frame as a message (for REST), empty before the first one.
  v1::Frame latest_frame() const;
  void Reinitialize() { reinitialize_ = true; }
  // The subject in front of the cameras, applied at the next frame (a new tracker): with a
  // calibrated model only the pose is labeled; without one the next initialization scales.
  // Thread-safe.
  void ChooseSubject(const std::string& code, double mass, std::optional<biomech::Model> calibrated);
  // Scale the chosen subject again at the next initialization (explicit recalibration).
  void Recalibrate();
  // The last calibration the tracker made by scaling (not one it was given), counted up: the
  // server stores each new one for the chosen subject. Thread-safe.
  struct Calibration {
    uint64_t generation = 0;  // 0: none yet
    std::string subject;      // chosen when it was made; empty: none
    v1::Subject calibration;
  };
  Calibration last_calibration() const;
  double camera_rate() const { return source_->rate(); }
  TrackerFilter filter() const { return options_.filter; }
  const biomech::Model& reference() const { return reference_; }
  // The current subject calibration (scale factors, mass) for a trial's settings.
  v1::TrialSettings settings() const;

 private:
  void SourceLoop();
  void PipelineLoop();

  const biomech::Model& reference_;
  TrackerOptions options_;
  std::unique_ptr<FrameSource> source_;
  FrameLoop loop_;  // the pipeline thread's
  v1::TrialSettings settings_;  // under latest_mu_
  // Subject changes for the pipeline thread, and the calibrations it made (under latest_mu_).
  struct PendingSubject {
    std::string code;
    double mass = 0;
    std::optional<biomech::Model> calibrated;
  };
  std::optional<PendingSubject> pending_subject_;
  std::string subject_;      // under latest_mu_, with subject_mass_ and from_store_
  double subject_mass_ = 0;
  bool from_store_ = false;
  std::optional<biomech::Model> calibrated_;  // pipeline thread: the tracker's, when from the store
  Calibration calibration_;
  DropOldestQueue<SourceFrame> queue_{64};
  Publish publish_;
  Record record_;
  v1::RawFrame raw_;
  std::thread source_thread_, pipeline_thread_;
  std::atomic<bool> running_{false}, reinitialize_{false}, realtime_{false};
  std::shared_ptr<const std::string> hello_;  // under latest_mu_
  std::shared_ptr<const std::string> MakeHello(const biomech::Model& m) const;
  mutable std::mutex latest_mu_;
  v1::Frame latest_;
  std::atomic<uint64_t> frames_{0};
  std::atomic<int> state_{v1::WAITING_FOR_MARKERS};
  std::chrono::steady_clock::time_point started_;
  bool demo_;
};

// The server's version, in the Hello and the status.
inline constexpr const char* kServerVersion = "myolive 0.1.0";

// The scaled model as the client draws it.
v1::ModelDrawing MakeDrawing(const biomech::Model& model);
// The model has the pelvis, thighs, shanks and feet the clinical library needs (its variables
// are in the frames once the subject is calibrated).
bool HasClinicalSegments(const biomech::Model& m);
// The clinical library's variables (biomech::ClinicalVariables) as Hello.clinical carries them.
google::protobuf::RepeatedPtrField<v1::ClinicalVariable> ClinicalVariablesMessage();

}  // namespace myolive::pipeline
