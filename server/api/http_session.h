// An HTTP connection (Beast's http_session), plain or TLS: it reads a request, hands it to a
// worker (routes.h) and writes the answer when the worker posts it back, whole or chunk by
// chunk, then reads the next; a WebSocket upgrade becomes a live session. The network thread
// only parses and writes: it never waits on a handler.
#pragma once

#include <boost/asio/ip/tcp.hpp>
#include <memory>

#include "server/api/shared_state.h"

namespace myolive::api {

// Runs the connection until the client closes it (TLS when state->tls is set).
void RunHttpSession(boost::asio::ip::tcp::socket socket, std::shared_ptr<SharedState> state);

}  // namespace myolive::api
