// What the listener, the sessions and the routes share (Beast's advanced_server's
// shared_state): the runtime, the options, the worker pool, the login limiter, the live
// service, and the set of live WebSocket clients with their drops and send latencies.
#pragma once

#include <atomic>
#include <boost/asio/io_context.hpp>
#include <boost/asio/ssl/context.hpp>
#include <chrono>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "server/api/live_service.h"
#include "server/api/login_limiter.h"
#include "server/api/reprocess.h"
#include "server/api/server.h"
#include "server/api/worker_pool.h"

namespace myolive::api {

using Clock = std::chrono::steady_clock;

// A live WebSocket client, over TCP or TLS: what the fan-out needs of it.
class LiveClient {
 public:
  virtual ~LiveClient() = default;
  // From any thread: the message goes to the client's strand and its bounded queue.
  virtual void Send(std::shared_ptr<const std::string> msg, Clock::time_point arrival = {}) = 0;
};

struct SharedState {
  SharedState(pipeline::Runtime* runtime, const ServerOptions& options);

  pipeline::Runtime* const runtime;  // null: a review server
  // The model trials are played and exported with: the runtime's, or the review server's.
  const biomech::Model& model() const { return runtime ? runtime->reference() : *options.review_model; }
  const ServerOptions options;
  boost::asio::io_context ioc;
  std::vector<std::thread> threads;
  std::unique_ptr<boost::asio::ssl::context> tls;  // set: every connection is TLS
  std::unique_ptr<WorkerPool> workers;
  LoginLimiter logins;
  LiveService live;
  std::unique_ptr<Reprocessor> reprocessor;  // with a database

  void Join(LiveClient* c);
  void Leave(LiveClient* c);
  // To every live client; `arrival`: the input frame's, for the send latencies.
  void Broadcast(std::shared_ptr<const std::string> msg, Clock::time_point arrival = {});
  void Event(const std::string& kind, const std::string& message);
  void CountDropped() { ++dropped_; }
  void AddLatency(float us);
  // The runtime's status with the clients, their drops, send latency and the recording.
  v1::Status Status();

 private:
  std::mutex mu_;
  std::set<LiveClient*> sessions_;
  std::atomic<uint64_t> dropped_{0};
  // Frame arrival → its bytes handed to the kernel, µs, the last 8192 writes of any client.
  std::mutex latency_mu_;
  std::vector<float> latency_us_ = std::vector<float>(8192, 0.f);
  size_t latency_count_ = 0;
};

}  // namespace myolive::api
