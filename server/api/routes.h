// The REST API under /api/v1 as one route table (docs: README "Server API"). Handlers run on a
// worker thread with that worker's database connection; each answers a whole response or a
// response streamed in chunks (a trial's frames), produced one chunk at a time so that a
// request holds a bounded amount of memory however long the trial.
#pragma once

#include <memory>
#include <optional>
#include <string>

#include "server/api/http_util.h"
#include "server/api/shared_state.h"

namespace myolive::api {

// The body of a streamed response, produced chunk by chunk on workers.
class ChunkSource {
 public:
  virtual ~ChunkSource() = default;
  // Appends the next chunk to *out; false when the body is complete (*out may hold its last
  // part). Throws on a failure (the connection is then closed: the body stays incomplete).
  virtual bool Next(storage::Database* db, std::string* out) = 0;
};

struct Reply {
  Response res;                         // streamed: its head only, sent chunked
  std::shared_ptr<ChunkSource> stream;  // set: the body
};

// The answer to an HTTP request (not an upgrade). `address`: the client's IP address.
Reply Answer(SharedState& st, const Request& req, const std::string& address, storage::Database* db);

// A WebSocket upgrade at /ws/live: the caller, or nullopt with the refusal in *refusal.
std::optional<storage::User> AdmitUpgrade(const Request& req, storage::Database* db,
                                          Response* refusal);

// At most this many frames per request for a trial's frames (an hour at 100 Hz), default 6000.
constexpr long long kMaxFramesPerRequest = 360000;
// Exports are built whole: at most this many frames (10 minutes at 100 Hz) per request; longer
// trials export in time ranges.
constexpr int64_t kMaxExportFrames = 60000;

}  // namespace myolive::api
