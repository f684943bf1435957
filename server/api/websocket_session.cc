#include "server/api/websocket_session.h"

#include <boost/asio.hpp>
#include <boost/beast.hpp>
#include <boost/beast/ssl.hpp>
#include <boost/beast/websocket.hpp>
#include <boost/beast/websocket/ssl.hpp>
#include <deque>

namespace myolive::api {

namespace beast = boost::beast;
namespace websocket = beast::websocket;
namespace net = boost::asio;

namespace {

v1::ServerMessage EventMessage(const std::string& kind, const std::string& message) {
  v1::ServerMessage e;
  e.mutable_event()->set_kind(kind);
  e.mutable_event()->set_message(message);
  return e;
}

template <class Stream>
class WebSocketSession : public LiveClient, public std::enable_shared_from_this<WebSocketSession<Stream>> {
 public:
  WebSocketSession(Stream&& stream, std::shared_ptr<SharedState> state, storage::User user)
      : ws_(std::move(stream)), state_(std::move(state)), watchdog_(ws_.get_executor()),
        user_(std::move(user)) {}
  ~WebSocketSession() { state_->Leave(this); }

  void Run(Request req) {
    beast::get_lowest_layer(ws_).expires_never();  // the WebSocket's own timeouts apply
    if (state_->options.socket_send_buffer > 0) {
      beast::error_code ec;
      beast::get_lowest_layer(ws_).socket().set_option(
          net::socket_base::send_buffer_size(state_->options.socket_send_buffer), ec);
    }
    ws_.set_option(websocket::stream_base::timeout::suggested(beast::role_type::server));
    ws_.read_message_max(64 * 1024);
    ws_.binary(true);
    ws_.async_accept(req, beast::bind_front_handler(&WebSocketSession::OnAccept, this->shared_from_this()));
  }

  void Send(std::shared_ptr<const std::string> msg, Clock::time_point arrival = {}) override {
    net::post(ws_.get_executor(), [self = this->shared_from_this(), msg = std::move(msg), arrival]() mutable {
      self->Enqueue(std::move(msg), arrival);
    });
  }

 private:
  void OnAccept(beast::error_code ec) {
    if (ec) return;
    state_->Join(this);
    Enqueue(state_->runtime->hello());
    Read();
    Watch();
  }

  // Once a second: a write in flight for longer than the stall limit means the client stopped
  // reading (its TCP window is full); close it so that it holds no resources.
  void Watch() {
    watchdog_.expires_after(std::chrono::seconds(1));
    watchdog_.async_wait([self = this->shared_from_this()](beast::error_code ec) {
      if (ec) return;
      if (self->writing_ && Clock::now() - self->write_started_ > self->state_->options.write_stall_limit) {
        beast::get_lowest_layer(self->ws_).close();
        return;
      }
      self->Watch();
    });
  }

  void Read() {
    ws_.async_read(buffer_, beast::bind_front_handler(&WebSocketSession::OnRead, this->shared_from_this()));
  }

  void OnRead(beast::error_code ec, size_t) {
    if (ec) {  // closed, timed out, or a message over read_message_max
      watchdog_.cancel();
      return;
    }
    v1::ClientMessage m;
    const bool ok = ws_.got_binary() && m.ParseFromArray(buffer_.data().data(), static_cast<int>(buffer_.size()));
    buffer_.consume(buffer_.size());
    if (!ok) {  // garbage or a text message: close cleanly, the server goes on
      ws_.async_close(websocket::close_reason(websocket::close_code::policy_error,
                                              "expected a binary myolive.v1.ClientMessage"),
                      [self = this->shared_from_this()](beast::error_code) {});
      return;
    }
    if (m.has_ping()) {  // at once, on this strand: the client's clock offset needs a short round trip
      v1::ServerMessage pong;
      pong.mutable_pong()->set_client_time_ms(m.ping().client_time_ms());
      pong.mutable_pong()->set_server_steady_ns(static_cast<uint64_t>(
          std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now().time_since_epoch()).count()));
      Reply(pong);
    }
    if (m.has_subscribe()) {
      const double hz = m.subscribe().max_rate_hz();
      min_interval_ = hz > 0 ? std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(0.999 / hz))
                             : Clock::duration::zero();
    }
    if (m.has_command()) {
      if (!MayCommand(user_)) {
        Reply(EventMessage("forbidden", "commands need the operator role; " + user_.name + " is a " +
                                            storage::ToString(user_.role)));
      } else if (!state_->workers->TryPost([self = this->shared_from_this(), c = m.command()](storage::Database* db) {
                   const LiveService::Answer a = self->state_->live.Command(c, self->user_, db);
                   if (a.status != 200) self->Send(std::make_shared<const std::string>(
                                            EventMessage("command_failed", a.body).SerializeAsString()));
                 })) {
        Reply(EventMessage("command_failed", "the server is busy: try again"));
      }
    }
    Read();
  }

  void Reply(const v1::ServerMessage& m) { Enqueue(std::make_shared<const std::string>(m.SerializeAsString())); }

  void Enqueue(std::shared_ptr<const std::string> msg, Clock::time_point arrival = {}) {
    // Frames under a Subscribe rate limit: only when due.
    if (arrival != Clock::time_point{} && min_interval_ > Clock::duration::zero()) {
      if (arrival - last_sent_ < min_interval_) return;
      last_sent_ = arrival;
    }
    // Keep the newest: drop the oldest waiting frame (never the one being written).
    if (queue_.size() >= state_->options.client_queue) {
      queue_.erase(queue_.begin() + (writing_ ? 1 : 0));
      state_->CountDropped();
    }
    queue_.push_back({std::move(msg), arrival});
    if (!writing_) Write();
  }

  void Write() {
    writing_ = true;
    write_started_ = Clock::now();
    ws_.async_write(net::buffer(*queue_.front().first),
                    beast::bind_front_handler(&WebSocketSession::OnWrite, this->shared_from_this()));
  }

  void OnWrite(beast::error_code ec, size_t) {
    writing_ = false;
    if (ec) {
      watchdog_.cancel();
      return;
    }
    if (queue_.front().second != Clock::time_point{})
      state_->AddLatency(std::chrono::duration<float, std::micro>(Clock::now() - queue_.front().second).count());
    queue_.pop_front();
    if (!queue_.empty()) Write();
  }

  websocket::stream<Stream> ws_;
  std::shared_ptr<SharedState> state_;
  beast::flat_buffer buffer_;
  std::deque<std::pair<std::shared_ptr<const std::string>, Clock::time_point>> queue_;
  Clock::duration min_interval_{};  // Subscribe{max_rate_hz}
  Clock::time_point last_sent_{};
  bool writing_ = false;
  Clock::time_point write_started_;
  net::steady_timer watchdog_;
  const storage::User user_;
};

}  // namespace

void RunWebSocketSession(beast::tcp_stream&& stream, std::shared_ptr<SharedState> state, storage::User user,
                         Request req) {
  std::make_shared<WebSocketSession<beast::tcp_stream>>(std::move(stream), std::move(state), std::move(user))
      ->Run(std::move(req));
}

void RunWebSocketSession(TlsStream&& stream, std::shared_ptr<SharedState> state, storage::User user,
                         Request req) {
  std::make_shared<WebSocketSession<TlsStream>>(std::move(stream), std::move(state), std::move(user))
      ->Run(std::move(req));
}

}  // namespace myolive::api
