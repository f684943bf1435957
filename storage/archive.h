// Pushing a lab's completed trials to the archive (archive issue): a PostgreSQL database that
// many lab servers push to and review servers read. A trial goes with its subject (and the
// subject's calibrations), its session, events, annotations, raw and result frames (the stored
// Protobuf bytes, unchanged) in one archive transaction: a crash or a lost connection in the
// middle leaves nothing of it there, and the next attempt starts it again. Rows keep their
// origin ('<lab>/t<id>', the lab store's identity from its meta table), so a trial pushed
// twice is stored once; subjects are matched by code. After the commit the lab notes the push
// (archive_pushes); were it to crash in between, the next push finds the trial and only notes it.
#pragma once

#include <atomic>
#include <condition_variable>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "myolive/v1/live.pb.h"
#include "storage/database.h"

namespace myolive::storage {

// The store's identity (meta 'origin').
std::string StoreOrigin(Database& db);
// The lab's completed trials not yet in the archive, oldest first (a reprocessed trial after
// the one it came from).
std::vector<int64_t> PendingPushes(Database& lab);
// Copies lab trial `trial` into `archive` (idempotent) and notes it in the lab; the archive's
// trial id. `abandon` (may be null) is polled between batches of frames: when it turns true the
// push is rolled back (DatabaseError).
int64_t PushTrial(Database& lab, Database& archive, int64_t trial, const std::atomic<bool>* abandon = nullptr);

struct ArchiverOptions {
  double poll_s = 1;          // looks for newly completed trials this often
  double retry_max_s = 30;    // after a failure: 1 s, 2 s, 4 s … up to this
  int nice = 15;              // below the pipeline, the network threads and the request workers
  // Progress lines ("archive: pushing trial 3 (6000 frames)…"); default: standard error.
  std::function<void(const std::string&)> log;
};

// The background pusher of a lab server: never in the live path (its own thread and
// connections, a low CPU priority); resumes after a crash or a lost connection.
class Archiver {
 public:
  Archiver(std::string lab, std::string archive, ArchiverOptions o = {});
  ~Archiver();  // stops; a push under way is rolled back and done again at the next start
  v1::ArchiveStatus status() const;

 private:
  void Loop();
  void Log(const std::string& line) const;
  const std::string lab_, archive_;
  const ArchiverOptions o_;
  mutable std::mutex mu_;
  std::condition_variable cv_;
  v1::ArchiveStatus status_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

}  // namespace myolive::storage
