#include "server/api/worker_pool.h"

#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <cstdio>

namespace myolive::api {

WorkerPool::WorkerPool(int threads, size_t max_waiting, storage::Database* shared, int nice)
    : max_waiting_(max_waiting) {
  for (int i = 0; i < std::max(1, threads); ++i) {
    storage::Database* db = shared;
    if (shared && shared->path() != ":memory:") {
      connections_.push_back(std::make_unique<storage::Database>(shared->path()));
      db = connections_.back().get();
    }
    threads_.emplace_back([this, db, nice] {
      // Linux's nice is per thread: below the pipeline and the network threads.
      if (setpriority(PRIO_PROCESS, static_cast<id_t>(syscall(SYS_gettid)), nice) != 0)
        std::perror("myolive: worker priority");
      Loop(db);
    });
  }
}

WorkerPool::~WorkerPool() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    stop_ = true;
    jobs_.clear();
  }
  cv_.notify_all();
  for (auto& t : threads_) t.join();
}

bool WorkerPool::TryPost(Job job) {
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (stop_ || jobs_.size() >= max_waiting_) return false;
    jobs_.push_back(std::move(job));
  }
  cv_.notify_one();
  return true;
}

void WorkerPool::Post(Job job) {
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (stop_) return;
    jobs_.push_back(std::move(job));
  }
  cv_.notify_one();
}

size_t WorkerPool::waiting() const {
  std::lock_guard<std::mutex> lock(mu_);
  return jobs_.size();
}

void WorkerPool::Loop(storage::Database* db) {
  while (true) {
    Job job;
    {
      std::unique_lock<std::mutex> lock(mu_);
      cv_.wait(lock, [&] { return stop_ || !jobs_.empty(); });
      if (stop_) return;
      job = std::move(jobs_.front());
      jobs_.pop_front();
    }
    try {
      job(db);
    } catch (const std::exception& e) {  // a job answers its own errors; this is a bug's last net
      std::fprintf(stderr, "myolive: a server job failed: %s\n", e.what());
    }
  }
}

}  // namespace myolive::api
