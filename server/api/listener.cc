#include "server/api/listener.h"

#include <boost/asio/post.hpp>
#include <boost/asio/strand.hpp>

#include "server/api/http_session.h"

namespace myolive::api {

namespace net = boost::asio;
using tcp = net::ip::tcp;

Listener::Listener(std::shared_ptr<SharedState> state, const tcp::endpoint& ep)
    : state_(std::move(state)), acceptor_(net::make_strand(state_->ioc)) {
  acceptor_.open(ep.protocol());
  acceptor_.set_option(net::socket_base::reuse_address(true));
  acceptor_.bind(ep);
  acceptor_.listen(net::socket_base::max_listen_connections);
}

void Listener::Run() { Accept(); }

void Listener::Accept() {
  // Each connection on its own strand.
  acceptor_.async_accept(net::make_strand(state_->ioc), [self = shared_from_this()](boost::system::error_code ec,
                                                                                    tcp::socket s) {
    if (!self->acceptor_.is_open()) return;
    if (!ec) RunHttpSession(std::move(s), self->state_);
    self->Accept();
  });
}

void Listener::Stop() {
  net::post(acceptor_.get_executor(), [self = shared_from_this()] {
    boost::system::error_code ec;
    self->acceptor_.close(ec);
  });
}

}  // namespace myolive::api
