// The demo server on loopback, a WebSocket client and a one-request HTTP client, for the
// server's tests.
#pragma once

#include <boost/asio.hpp>
#include <boost/beast.hpp>
#include <boost/beast/websocket.hpp>
#include <functional>
#include <gtest/gtest.h>
#include <google/protobuf/util/json_util.h>

#include "drivers/virtual_lab/live_source.h"
#include "server/api/server.h"
#include "tests/biomech/test_util.h"

namespace myolive::api::testing_server {

namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
namespace net = boost::asio;
using tcp = net::ip::tcp;
using myolive::testing::DefaultModel;

struct DemoServer {
  pipeline::Runtime runtime;
  Server server;
  uint16_t port;
  explicit DemoServer(storage::Database* db = nullptr, storage::Recorder* recorder = nullptr,
                      pipeline::TrackerFilter filter = pipeline::TrackerFilter::kEkfK,
                      const std::function<void(ServerOptions*)>& tweak = {})
      : runtime(DefaultModel(), [filter] {
          pipeline::TrackerOptions o;
          o.subject_mass = 70;
          o.filter = filter;
          return o;
        }(),
                std::make_unique<vlab::LiveSource>(
                    DefaultModel(), 1,
                    filter == pipeline::TrackerFilter::kEkfD ? vlab::DemoMotions{{"jump", 10}} : vlab::DefaultDemoMotions()),
                true),
        server(&runtime, [db, recorder, &tweak] {
          ServerOptions o;
          o.port = 0;
          o.db = db;
          o.recorder = recorder;
          if (tweak) tweak(&o);
          return o;
        }()) {
    if (recorder)
      runtime.SetRecord([recorder](const v1::RawFrame& raw, std::shared_ptr<const std::string> m) {
        recorder->Push(raw, std::move(m));
      });
    port = server.Start();
    runtime.Start([this](std::shared_ptr<const std::string> m, auto arrival) { server.Broadcast(std::move(m), arrival); });
  }
  ~DemoServer() {
    runtime.Stop();
    server.Stop();
  }
};

struct Client {
  net::io_context ioc;
  websocket::stream<tcp::socket> ws{ioc};
  // cookie / origin: request headers of the upgrade (empty: none).
  explicit Client(uint16_t port, const std::string& cookie = "", const std::string& origin = "") {
    tcp::resolver r(ioc);
    net::connect(ws.next_layer(), r.resolve("127.0.0.1", std::to_string(port)));
    ws.set_option(websocket::stream_base::decorator([&](websocket::request_type& req) {
      if (!cookie.empty()) req.set(http::field::cookie, cookie);
      if (!origin.empty()) req.set(http::field::origin, origin);
    }));
    ws.handshake("127.0.0.1:" + std::to_string(port), "/ws/live");
  }
  v1::ServerMessage Read() {
    beast::flat_buffer b;
    ws.read(b);
    v1::ServerMessage m;
    EXPECT_TRUE(m.ParseFromArray(b.data().data(), static_cast<int>(b.size())));
    return m;
  }
};

// One request on a fresh connection: the whole response.
inline http::response<http::string_body> Exchange(uint16_t port, const std::string& target,
                                                  http::verb verb = http::verb::get, const std::string& body = "",
                                                  const std::vector<std::pair<http::field, std::string>>& headers = {}) {
  net::io_context ioc;
  beast::tcp_stream s(ioc);
  tcp::resolver r(ioc);
  s.connect(r.resolve("127.0.0.1", std::to_string(port)));
  http::request<http::string_body> req{verb, target, 11};
  req.set(http::field::host, "127.0.0.1");
  for (const auto& [f, v] : headers) req.set(f, v);
  req.body() = body;
  req.prepare_payload();
  http::write(s, req);
  beast::flat_buffer b;
  http::response<http::string_body> res;
  http::read(s, b, res);
  return res;
}

// Its body; the status and the Set-Cookie header where asked.
inline std::string Get(uint16_t port, const std::string& target, http::verb verb = http::verb::get,
                       const std::string& body = "", int* status = nullptr,
                       const std::vector<std::pair<http::field, std::string>>& headers = {},
                       std::string* set_cookie = nullptr) {
  const http::response<http::string_body> res = Exchange(port, target, verb, body, headers);
  if (status) *status = res.result_int();
  if (set_cookie) *set_cookie = std::string(res[http::field::set_cookie]);
  return res.body();
}

// GET /api/v1/status parsed (a default Status if the answer is not one).
inline v1::Status StatusOf(uint16_t port, const std::vector<std::pair<http::field, std::string>>& headers = {}) {
  v1::Status st;
  google::protobuf::util::JsonParseOptions lenient;
  lenient.ignore_unknown_fields = true;
  (void)google::protobuf::util::JsonStringToMessage(Get(port, "/api/v1/status", http::verb::get, "", nullptr, headers), &st,
                                                    lenient);
  return st;
}

}  // namespace myolive::api::testing_server
