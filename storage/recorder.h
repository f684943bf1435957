// The lossless recorder (storage issue): frames from the pipeline thread go into a queue (never
// blocking it); the recorder's own thread writes them to SQLite in one transaction per batch
// (every 100 ms). The queue may grow within a memory budget while the disk lags; beyond it,
// frames are refused and the gap is written as an explicit "gap" event of the trial — never
// dropped silently. A kill leaves every committed batch (WAL).
#pragma once

#include <atomic>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "myolive/v1/live.pb.h"
#include "storage/database.h"

namespace myolive::storage {

struct TrialSpec {
  std::string name;
  std::string subject_code;  // empty: no subject yet
  std::string operator_name;
  double camera_rate = 0;
  std::string filter = "ekf-k";
  std::string settings = "{}";   // JSON
  std::string model_hash;
};

struct RecorderStats {
  int64_t trial_id = 0;        // 0: not recording
  uint64_t committed = 0;      // frames of this trial in the database
  uint64_t dropped = 0;        // frames refused over the memory budget (all trials)
  uint64_t batches = 0;
  uint64_t bytes = 0;          // blob bytes written (all trials)
};

// A result frame as stored: without what the model recomputes from the coordinates (poses,
// estimated markers, muscle paths) and without the points (they are in the raw frame).
void CompactForStorage(v1::Frame* f);
// Undoes the packing of CompactForStorage (what ReadResultFrames returns).
void ExpandFromStorage(v1::Frame* f);

class Recorder {
 public:
  // Opens its own connection to `path`. batch_ms: the commit period.
  explicit Recorder(const std::string& path, size_t memory_budget = size_t(256) << 20,
                    int batch_ms = 100);
  ~Recorder();  // commits what is queued

  // Creates the session (when the subject changes) and trial rows; returns the trial id.
  // Throws DatabaseError (e.g. already recording, unknown subject).
  int64_t Start(const TrialSpec& spec);
  // Commits everything queued, sets the trial's end and frame count (and its settings JSON when
  // given: the calibration may change during a trial). No-op when idle.
  void Stop(const std::string& settings_json = "");
  bool recording() const { return trial_ != 0; }
  RecorderStats stats() const;

  // From the pipeline thread: queues a frame of the current trial (ignored when idle).
  // `result` is a serialized ServerMessage with a Frame (null: none with this raw frame), stored
  // under the frame's own number and time (the EKF-D's smoother reports frames late), compactly (without what
  // the model recomputes from the coordinates: poses, estimated markers, muscle paths).
  void Push(const v1::RawFrame& raw, std::shared_ptr<const std::string> result);

 private:
  struct Item {
    int64_t trial;
    uint64_t number;
    double time;
    std::string raw;
    std::shared_ptr<const std::string> result;
  };
  void Loop();
  void Write(std::vector<Item>* batch);

  Database db_;
  const size_t budget_;
  const int batch_ms_;
  mutable std::mutex mu_;
  std::condition_variable cv_, flushed_;
  std::vector<Item> queue_;
  size_t queued_bytes_ = 0;
  bool stop_ = false, flush_ = false;
  uint64_t gap_first_ = 0, gap_count_ = 0;  // refused frames not yet written as an event
  std::atomic<int64_t> trial_{0};
  std::atomic<uint64_t> committed_{0}, dropped_{0}, batches_{0}, bytes_{0};
  std::thread thread_;
};

}  // namespace myolive::storage
