#include "server/api/http_session.h"

#include <boost/asio.hpp>
#include <boost/beast.hpp>
#include <boost/beast/ssl.hpp>
#include <boost/beast/websocket.hpp>

#include "server/api/routes.h"
#include "server/api/websocket_session.h"

namespace myolive::api {

namespace beast = boost::beast;
namespace websocket = beast::websocket;
namespace net = boost::asio;
using tcp = net::ip::tcp;

namespace {

template <class Stream>
class HttpSession : public std::enable_shared_from_this<HttpSession<Stream>> {
 public:
  static constexpr bool kTls = std::is_same_v<Stream, TlsStream>;
  HttpSession(Stream&& stream, std::shared_ptr<SharedState> state)
      : stream_(std::move(stream)), state_(std::move(state)) {
    beast::error_code ec;
    const auto ep = beast::get_lowest_layer(stream_).socket().remote_endpoint(ec);
    if (!ec) address_ = ep.address().to_string();
  }

  void Run() {
    if constexpr (kTls) {
      beast::get_lowest_layer(stream_).expires_after(std::chrono::seconds(30));
      stream_.async_handshake(net::ssl::stream_base::server, [self = this->shared_from_this()](beast::error_code ec) {
        if (!ec) self->Read();  // a failed handshake (plain HTTP, bad client) just closes
      });
    } else {
      Read();
    }
  }

 private:
  void Close() {
    beast::error_code ec;
    if constexpr (kTls) {
      beast::get_lowest_layer(stream_).expires_after(std::chrono::seconds(5));
      stream_.async_shutdown([self = this->shared_from_this()](beast::error_code) {});
    } else {
      stream_.socket().shutdown(tcp::socket::shutdown_send, ec);
    }
  }

  void Read() {
    parser_.emplace();
    parser_->body_limit(64 * 1024);
    beast::get_lowest_layer(stream_).expires_after(std::chrono::seconds(30));
    http::async_read(stream_, buffer_, *parser_, beast::bind_front_handler(&HttpSession::OnRead, this->shared_from_this()));
  }

  void OnRead(beast::error_code ec, size_t) {
    if (ec == http::error::end_of_stream) return Close();
    if (ec) {  // malformed HTTP, too large, timeout: answer 400 when possible, then close
      if (ec != beast::error::timeout && beast::get_lowest_layer(stream_).socket().is_open()) {
        Request dummy;
        dummy.version(11);
        Send(Reply{Problem(dummy, http::status::bad_request, ec.message()), nullptr}, true);
      }
      return;
    }
    auto req = std::make_shared<Request>(parser_->release());
    beast::get_lowest_layer(stream_).expires_never();  // the worker's time is not the client's
    const bool posted = state_->workers->TryPost([self = this->shared_from_this(), req](storage::Database* db) {
      if (websocket::is_upgrade(*req)) {
        auto refusal = std::make_shared<Response>();
        std::optional<storage::User> user;
        if (self->state_->runtime)
          user = AdmitUpgrade(*req, db, refusal.get());
        else
          *refusal = Problem(*req, http::status::not_found, "a review server has no live stream");
        net::post(self->stream_.get_executor(), [self, req, user = std::move(user), refusal]() mutable {
          if (!user) return self->Send(Reply{std::move(*refusal), nullptr}, true);
          self->Upgrade(std::move(*user), std::move(*req));
        });
        return;
      }
      auto reply = std::make_shared<Reply>(Answer(*self->state_, *req, self->address_, db));
      net::post(self->stream_.get_executor(), [self, reply, close = !req->keep_alive()]() mutable {
        self->Send(std::move(*reply), close);
      });
    });
    if (!posted) {  // the workers' queue is full: say so at once
      Response busy = Problem(*req, http::status::service_unavailable, "the server is busy: try again");
      busy.set(http::field::retry_after, "1");
      Send(Reply{std::move(busy), nullptr}, !req->keep_alive());
    }
  }

  void Upgrade(storage::User user, Request req) {
    if constexpr (kTls)
      RunWebSocketSession(std::move(stream_), state_, std::move(user), std::move(req));
    else
      RunWebSocketSession(beast::tcp_stream(stream_.release_socket()), state_, std::move(user), std::move(req));
  }

  void Send(Reply reply, bool close) {
    beast::get_lowest_layer(stream_).expires_after(std::chrono::seconds(60));
    if (!reply.stream) {
      auto res = std::make_shared<Response>(std::move(reply.res));
      http::async_write(stream_, *res, [self = this->shared_from_this(), res, close](beast::error_code ec, size_t) {
        if (ec || close) return self->Close();
        self->Read();
      });
      return;
    }
    // Streamed: the head with chunked transfer coding, then a chunk per worker job.
    auto head = std::make_shared<http::response<http::empty_body>>(reply.res.result(), reply.res.version());
    for (const auto& field : reply.res)
      if (field.name() != http::field::content_length) head->set(field.name_string(), field.value());
    head->keep_alive(!close);
    head->chunked(true);
    auto serializer = std::make_shared<http::response_serializer<http::empty_body>>(*head);
    http::async_write_header(stream_, *serializer,
                             [self = this->shared_from_this(), head, serializer, source = reply.stream,
                              close](beast::error_code ec, size_t) {
                               if (ec) return self->Close();
                               self->NextChunk(source, close);
                             });
  }

  void NextChunk(std::shared_ptr<ChunkSource> source, bool close) {
    state_->workers->Post([self = this->shared_from_this(), source, close](storage::Database* db) {
      auto chunk = std::make_shared<std::string>();
      bool more = false, failed = false;
      try {
        more = source->Next(db, chunk.get());
      } catch (const std::exception& e) {
        std::fprintf(stderr, "myolive: a streamed response failed: %s\n", e.what());
        failed = true;
      }
      net::post(self->stream_.get_executor(), [self, source, chunk, more, failed, close] {
        if (failed) return beast::get_lowest_layer(self->stream_).close();  // the body stays incomplete
        self->WriteChunk(source, chunk, more, close);
      });
    });
  }

  void WriteChunk(std::shared_ptr<ChunkSource> source, std::shared_ptr<std::string> chunk, bool more, bool close) {
    beast::get_lowest_layer(stream_).expires_after(std::chrono::seconds(60));
    auto done = [self = this->shared_from_this(), source, chunk, more, close](beast::error_code ec, size_t) {
      if (ec) return self->Close();
      if (more) return self->NextChunk(source, close);
      self->WriteLast(close);
    };
    if (chunk->empty()) return done({}, 0);
    net::async_write(stream_, http::make_chunk(net::const_buffer(chunk->data(), chunk->size())), std::move(done));
  }

  void WriteLast(bool close) {
    net::async_write(stream_, http::make_chunk_last(), [self = this->shared_from_this(), close](beast::error_code ec, size_t) {
      if (ec || close) return self->Close();
      self->Read();
    });
  }

  Stream stream_;
  beast::flat_buffer buffer_;
  std::shared_ptr<SharedState> state_;
  std::optional<http::request_parser<http::string_body>> parser_;
  std::string address_;
};

}  // namespace

void RunHttpSession(tcp::socket socket, std::shared_ptr<SharedState> state) {
  beast::error_code ignored;
  socket.set_option(tcp::no_delay(true), ignored);  // no Nagle: frames leave at once
  if (state->tls)
    std::make_shared<HttpSession<TlsStream>>(TlsStream(std::move(socket), *state->tls), state)->Run();
  else
    std::make_shared<HttpSession<beast::tcp_stream>>(beast::tcp_stream(std::move(socket)), state)->Run();
}

}  // namespace myolive::api
