// Reprocessing a recorded trial (storage issue, section 4): its raw frames run through the same
// causal pipeline again, with other settings, into a new trial whose results refer to the
// original's raw frames (trials.source_trial). Runs on its own thread and database connection;
// progress is the new trial's frame count and state ("processing", "done", "failed: …").
#pragma once

#include <atomic>
#include <string>
#include <thread>

#include "server/biomech/model.h"

namespace myolive::api {

struct ReprocessOptions {
  std::string filter = "ekf-k";  // "ekf-k", "reference" (the paper's offline settings) or "ekf-d"
  double sigma_w2 = 0;           // EKF plant noise; 0: the filter's default
  double subject_mass = 0;       // kg; 0: the original trial's
};

class Reprocessor {
 public:
  Reprocessor(std::string db_path, const biomech::Model& reference);
  ~Reprocessor();
  // Creates the new trial and starts; returns its id. Throws std::invalid_argument (no such
  // trial, bad options) or std::runtime_error (one reprocessing at a time).
  int64_t Start(int64_t source_trial, const ReprocessOptions& options, const std::string& user);
  bool busy() const { return busy_; }

 private:
  void Run(int64_t source, int64_t target, ReprocessOptions options);
  std::string path_;
  const biomech::Model& reference_;
  std::thread thread_;
  std::atomic<bool> busy_{false};
};

}  // namespace myolive::api
