// The HTTP and WebSocket server (Boost.Beast 1.74), in the shape of Beast's advanced_server:
// a listener (listener.h), an HTTP session per connection (http_session.h), a WebSocket session
// per live client at /ws/live (websocket_session.h), the state they share (shared_state.h), the
// REST routes (routes.h) and the live commands (live_service.h). The network threads only read
// and write: every handler runs on a bounded worker pool (worker_pool.h), so the live frames
// never wait on a request. Every frame is serialized once by the pipeline and shared.
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>

#include "server/api/login_limiter.h"
#include "server/pipeline/runtime.h"
#include "storage/archive.h"
#include "storage/export.h"
#include "storage/recorder.h"
#include "storage/users.h"

namespace myolive::api {

struct ServerOptions {
  std::string bind = "127.0.0.1";
  uint16_t port = 8080;  // 0: any free port
  int threads = 1;       // network threads
  int workers = 2;       // request handlers (at a lower CPU priority)
  size_t max_waiting_requests = 64;  // beyond: 503 at once
  size_t client_queue = 16;  // frames buffered per client before the oldest are dropped
  // A client whose socket takes no data for this long (it stopped reading) is disconnected.
  std::chrono::milliseconds write_stall_limit{5000};
  int socket_send_buffer = 0;  // bytes per client socket; 0: the system's default
  // The built web client (web/dist): served at / with index.html for unknown non-API paths.
  // Empty or without index.html: a small built-in page instead.
  std::string web_root;
  // Users and tokens. Without a database (demo on loopback) nobody logs in and every caller is
  // the operator "demo". With one, /api/v1 and /ws/live need a session cookie or an API token
  // (Authorization: Bearer), WebSocket upgrades must come from the page's own origin, and
  // commands need the operator or admin role.
  storage::Database* db = nullptr;
  double session_hours = 12;
  LoginLimits login_limits;
  // TLS (PEM files): when set, every connection is HTTPS/WSS and the session cookie is Secure.
  std::string tls_certificate, tls_private_key;
  // Recording (start/stop commands); none: the commands answer 409.
  storage::Recorder* recorder = nullptr;
  // The background pushes to the archive, for the status; none: no archive configured.
  const storage::Archiver* archiver = nullptr;
  // A review server (serve --review): no runtime, no live stream; the model its trials are
  // played and exported with.
  const biomech::Model* review_model = nullptr;
};

struct SharedState;
class Listener;

class Server {
 public:
  // `runtime` null: a review server (options.review_model and options.db are then required).
  Server(pipeline::Runtime* runtime, const ServerOptions& options);
  ~Server();
  // Binds and starts the network threads and the workers; returns the bound port. Throws on
  // bind errors and unusable TLS files.
  uint16_t Start();
  void Stop();
  // For the runtime's publish callback: shares one serialized message with every client.
  // `arrival`: the input frame's arrival, for the send-latency figures in the status.
  void Broadcast(std::shared_ptr<const std::string> message,
                 std::chrono::steady_clock::time_point arrival = {});

  // The runtime's status with the clients, their drops, send latency and recording.
  v1::Status status() const;

 private:
  std::shared_ptr<SharedState> state_;
  std::shared_ptr<Listener> listener_;
  std::unique_ptr<class CalibrationTimer> calibrations_;
};

// The names an export of a trial recorded with model m uses (storage/export.h).
storage::ExportNames ExportNamesOf(const biomech::Model& m);

}  // namespace myolive::api
