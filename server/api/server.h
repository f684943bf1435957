// The HTTP and WebSocket server (Boost.Beast 1.74), shaped like Beast's chat-multi example:
// a listener, an HTTP session per connection (REST under /api/v1, a built-in page at /), and a
// WebSocket session per live client at /ws/live with its own strand and a bounded queue that
// keeps the newest frames. Every frame is serialized once by the pipeline and shared.
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>

#include "server/pipeline/runtime.h"
#include "storage/export.h"
#include "storage/recorder.h"
#include "storage/users.h"

namespace myolive::api {

struct ServerOptions {
  std::string bind = "127.0.0.1";
  uint16_t port = 8080;  // 0: any free port
  int threads = 1;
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
  // TLS (PEM files): when set, every connection is HTTPS/WSS and the session cookie is Secure.
  std::string tls_certificate, tls_private_key;
  // Recording (start/stop commands); none: the commands answer 409.
  storage::Recorder* recorder = nullptr;
};

class Server {
 public:
  Server(pipeline::Runtime* runtime, const ServerOptions& options);
  ~Server();
  // Binds and starts the network threads; returns the bound port. Throws on bind errors.
  uint16_t Start();
  void Stop();
  // For the runtime's publish callback: shares one serialized message with every client.
  // `arrival`: the input frame's arrival, for the send-latency figures in the status.
  void Broadcast(std::shared_ptr<const std::string> message,
                 std::chrono::steady_clock::time_point arrival = {});

  // The runtime's status with the clients, their drops, send latency and recording.
  v1::Status status() const;

  struct State;

 private:
  std::shared_ptr<State> state_;
};

// The names an export of a trial recorded with model m uses (storage/export.h).
storage::ExportNames ExportNamesOf(const biomech::Model& m);

}  // namespace myolive::api
