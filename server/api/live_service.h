// The live commands (choose a subject, recalibrate, reinitialize, start and stop recording) as
// one small service that the REST routes and the WebSocket sessions both call, on a worker
// thread with that worker's database connection; and the calibrations the tracker makes,
// stored for the chosen subject.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <mutex>
#include <string>

#include "myolive/v1/server.pb.h"
#include "server/pipeline/runtime.h"
#include "storage/database.h"
#include "storage/recorder.h"
#include "storage/users.h"

namespace myolive::api {

class LiveService {
 public:
  // `event(kind, message)`: tells every live client (e.g. "recording_started").
  using Event = std::function<void(const std::string& kind, const std::string& message)>;
  LiveService(pipeline::Runtime* runtime, storage::Recorder* recorder, Event event);

  struct Answer {
    int status = 200;   // HTTP status
    std::string body;   // JSON when 200, else the problem's detail
  };
  // `db`: none without a database (subjects and recording then answer 409).
  Answer Command(const v1::Command& c, const storage::User& user, storage::Database* db);
  // A calibration the tracker made since the last call, stored for the subject chosen then.
  void StoreNewCalibrations(storage::Database& db);
  uint32_t calibrations_stored() const { return calibrations_stored_; }

 private:
  pipeline::Runtime* runtime_;
  storage::Recorder* recorder_;
  Event event_;
  std::mutex mu_;
  std::string chosen_subject_;     // under mu_: for the trials recorded
  uint64_t stored_generation_ = 0;  // under mu_
  std::atomic<uint32_t> calibrations_stored_{0};
};

}  // namespace myolive::api
