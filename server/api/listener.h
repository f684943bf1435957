// Accepts connections on the server's address; each becomes an HTTP session (Beast's listener).
#pragma once

#include <boost/asio/ip/tcp.hpp>
#include <memory>

#include "server/api/shared_state.h"

namespace myolive::api {

class Listener : public std::enable_shared_from_this<Listener> {
 public:
  // Binds and listens; throws boost::system::system_error on bind errors.
  Listener(std::shared_ptr<SharedState> state, const boost::asio::ip::tcp::endpoint& endpoint);
  uint16_t port() const { return acceptor_.local_endpoint().port(); }
  void Run();   // accepts until Stop
  void Stop();  // from any thread

 private:
  void Accept();
  std::shared_ptr<SharedState> state_;
  boost::asio::ip::tcp::acceptor acceptor_;
};

}  // namespace myolive::api
