// The server's slow work off the network threads (live-stream issue): password hashing,
// database reads and writes, recomputing a trial's frames, exports and reprocessing control run
// on a small pool of worker threads at a lower CPU priority than the pipeline and the network
// threads, each with its own database connection; their answers are posted back to the
// connection that asked. The queue is bounded: a request beyond it is answered 503 at once.
#pragma once

#include <condition_variable>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "storage/database.h"

namespace myolive::api {

class WorkerPool {
 public:
  // The database for job `db` parameters: `shared` (may be null: no database); with a file,
  // each worker opens its own connection to the same file.
  using Job = std::function<void(storage::Database* db)>;
  WorkerPool(int threads, size_t max_waiting, storage::Database* shared, int nice = 10);
  ~WorkerPool();  // finishes the jobs under way, drops those waiting

  // A new request's job; false (and nothing queued) when max_waiting jobs already wait.
  bool TryPost(Job job);
  // A job that continues accepted work (the next chunk of a streamed response): never refused;
  // at most one per open stream waits.
  void Post(Job job);
  size_t waiting() const;

 private:
  void Loop(storage::Database* db);
  const size_t max_waiting_;
  mutable std::mutex mu_;
  std::condition_variable cv_;
  std::deque<Job> jobs_;
  bool stop_ = false;
  std::vector<std::unique_ptr<storage::Database>> connections_;
  std::vector<std::thread> threads_;
};

}  // namespace myolive::api
