// A live client at /ws/live (Beast's websocket_session): its own strand, a bounded queue that
// keeps the newest frames, a watchdog that closes a client that stopped reading, and the
// client's messages (Subscribe, Command: the command runs on a worker).
#pragma once

#include <boost/beast/core/tcp_stream.hpp>
#include <boost/beast/ssl/ssl_stream.hpp>
#include <memory>

#include "server/api/http_util.h"
#include "server/api/shared_state.h"

namespace myolive::api {

using TlsStream = boost::beast::ssl_stream<boost::beast::tcp_stream>;

// Accepts the upgrade `req` on the stream and runs the session until the client leaves.
void RunWebSocketSession(boost::beast::tcp_stream&& stream, std::shared_ptr<SharedState> state,
                         storage::User user, Request req);
void RunWebSocketSession(TlsStream&& stream, std::shared_ptr<SharedState> state, storage::User user,
                         Request req);

}  // namespace myolive::api
