// The live stream while other clients work the server (live-stream issue): the demo server with
// a database, one WebSocket viewer at 100 Hz, and each of: nothing; 4 clients fetching a recorded
// trial's frames (30 s per request) in a loop; 2 clients downloading its C3D export in a loop;
// 20 failed logins per second; all of them at once. Reports the frames the viewer received and
// the gaps between consecutive frames (median, p99, worst).
//   build/bin/myolive_server_contention [seconds per scenario, default 8]
#include <algorithm>
#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <thread>
#include <utility>  // Boost 1.74's awaitable.hpp needs std::exchange

#include <boost/asio.hpp>
#include <boost/beast.hpp>
#include <boost/beast/websocket.hpp>

#include "drivers/virtual_lab/live_source.h"
#include "server/api/server.h"
#include "server/models/model_loader.h"
#include "storage/recorder.h"
#include "storage/users.h"

namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
namespace net = boost::asio;
using tcp = net::ip::tcp;
using Clock = std::chrono::steady_clock;
using namespace myolive;

namespace {

// One request on a fresh connection; the status, the body's size and (when asked) a cookie.
int Request(uint16_t port, http::verb verb, const std::string& target, const std::string& body,
            const std::string& cookie, size_t* bytes = nullptr, std::string* set_cookie = nullptr) {
  try {
    net::io_context ioc;
    beast::tcp_stream s(ioc);
    s.connect(tcp::endpoint(net::ip::make_address("127.0.0.1"), port));
    http::request<http::string_body> req{verb, target, 11};
    req.set(http::field::host, "127.0.0.1");
    if (!cookie.empty()) req.set(http::field::cookie, cookie);
    if (!body.empty()) req.set(http::field::content_type, "application/json");
    req.body() = body;
    req.prepare_payload();
    http::write(s, req);
    beast::flat_buffer b;
    http::response_parser<http::string_body> p;
    p.body_limit(std::numeric_limits<uint64_t>::max());
    http::read(s, b, p);
    if (bytes) *bytes = p.get().body().size();
    if (set_cookie) *set_cookie = std::string(p.get()[http::field::set_cookie]);
    return p.get().result_int();
  } catch (const std::exception&) {
    return 0;
  }
}

struct Viewer {
  net::io_context ioc;
  websocket::stream<tcp::socket> ws{ioc};
  beast::flat_buffer buf;
  std::mutex mu;
  std::vector<Clock::time_point> arrivals;
  bool counting = false;
  std::thread thread;
  Viewer(uint16_t port, const std::string& cookie) {
    ws.next_layer().connect(tcp::endpoint(net::ip::make_address("127.0.0.1"), port));
    ws.set_option(websocket::stream_base::decorator([cookie](websocket::request_type& r) {
      r.set(http::field::cookie, cookie);
    }));
    ws.handshake("127.0.0.1:" + std::to_string(port), "/ws/live");
    Read();
    thread = std::thread([this] { ioc.run(); });
  }
  ~Viewer() {
    ioc.stop();
    thread.join();
  }
  void Read() {
    ws.async_read(buf, [this](beast::error_code ec, size_t) {
      if (ec) return;
      const auto now = Clock::now();
      v1::ServerMessage m;
      if (m.ParseFromArray(buf.data().data(), static_cast<int>(buf.size())) && m.has_frame()) {
        std::lock_guard<std::mutex> lock(mu);
        if (counting) arrivals.push_back(now);
      }
      buf.consume(buf.size());
      Read();
    });
  }
  void Begin() {
    std::lock_guard<std::mutex> lock(mu);
    arrivals.clear();
    counting = true;
  }
  std::vector<Clock::time_point> End() {
    std::lock_guard<std::mutex> lock(mu);
    counting = false;
    return arrivals;
  }
};

struct Load {
  std::string name;
  std::vector<std::function<void(const std::atomic<bool>& stop, std::atomic<long>& done)>> clients;
};

}  // namespace

int main(int argc, char** argv) {
  const double seconds = argc > 1 ? std::atof(argv[1]) : 8;
  const std::string path = (std::filesystem::temp_directory_path() / "myolive_contention.sqlite").string();
  for (const char* ext : {"", "-wal", "-shm"}) std::filesystem::remove(path + ext);
  const biomech::Model model = models::BuildModel(models::DefaultModelSpec());
  storage::Database db(path);
  storage::AddUser(db, "op", storage::Role::kOperator, "operator-password");
  storage::Recorder recorder(path);
  pipeline::TrackerOptions o;
  o.subject_mass = 70;
  pipeline::Runtime runtime(model, o, std::make_unique<vlab::LiveSource>(model), true);
  runtime.SetRecord([&recorder](const v1::RawFrame& raw, std::shared_ptr<const std::string> m) {
    recorder.Push(raw, std::move(m));
  });
  api::ServerOptions so;
  so.port = 0;
  so.db = &db;
  so.recorder = &recorder;
  api::Server server(&runtime, so);
  const uint16_t port = server.Start();
  runtime.Start([&server](std::shared_ptr<const std::string> m, auto arrival) { server.Broadcast(std::move(m), arrival); });

  std::string set_cookie;
  if (Request(port, http::verb::post, "/api/v1/login", R"({"name":"op","password":"operator-password"})", "",
              nullptr, &set_cookie) != 200) {
    fprintf(stderr, "login failed\n");
    return 1;
  }
  const std::string cookie = set_cookie.substr(0, set_cookie.find(';'));
  const double record_s = 32;
  printf("recording %.0f s of the demo as trial 1…\n", record_s);
  Request(port, http::verb::post, "/api/v1/live/commands", R"({"startRecording":{"trialName":"walk"}})", cookie);
  std::this_thread::sleep_for(std::chrono::duration<double>(record_s));
  Request(port, http::verb::post, "/api/v1/live/commands", R"({"stopRecording":{}})", cookie);
  Viewer viewer(port, cookie);

  auto frames = [&](const std::atomic<bool>& stop, std::atomic<long>& done) {
    while (!stop) {
      size_t n = 0;
      if (Request(port, http::verb::get, "/api/v1/trials/1/frames?from=0&to=30&format=protobuf", "", cookie, &n) == 200 && n > 0) ++done;
    }
  };
  auto c3d = [&](const std::atomic<bool>& stop, std::atomic<long>& done) {
    while (!stop) {
      size_t n = 0;
      if (Request(port, http::verb::get, "/api/v1/trials/1/export?format=c3d", "", cookie, &n) == 200 && n > 0) ++done;
    }
  };
  auto logins = [&](const std::atomic<bool>& stop, std::atomic<long>& done) {
    auto next = Clock::now();
    for (long i = 0; !stop; ++i) {  // 20 per second, one after another
      Request(port, http::verb::post, "/api/v1/login",
              R"({"name":")" + std::string(i % 2 ? "op" : "nobody") + R"(","password":"guess)" + std::to_string(i) + "\"}", "");
      ++done;
      next += std::chrono::milliseconds(50);
      std::this_thread::sleep_until(next);
    }
  };
  std::vector<Load> loads = {{"nothing", {}},
                             {"4 clients fetch 30 s of a trial's frames", {frames, frames, frames, frames}},
                             {"2 clients download C3D exports", {c3d, c3d}},
                             {"20 failed logins per second", {logins}},
                             {"all of the above at once", {frames, frames, frames, frames, c3d, c3d, logins}}};
  printf("\n| while another client… | frames received in %.0f s | of sent | median gap | p99 | worst | requests done |\n|---|---|---|---|---|---|---|\n", seconds);
  for (const Load& load : loads) {
    std::atomic<bool> stop{false};
    std::atomic<long> done{0};
    std::vector<std::thread> clients;
    for (const auto& c : load.clients) clients.emplace_back([&] { c(stop, done); });
    std::this_thread::sleep_for(std::chrono::milliseconds(500));  // the load under way
    const uint64_t sent0 = runtime.status().frames();
    viewer.Begin();
    std::this_thread::sleep_for(std::chrono::duration<double>(seconds));
    const std::vector<Clock::time_point> a = viewer.End();
    const uint64_t sent = runtime.status().frames() - sent0;
    stop = true;
    for (auto& t : clients) t.join();
    std::vector<double> gaps;
    for (size_t i = 1; i < a.size(); ++i) gaps.push_back(std::chrono::duration<double, std::milli>(a[i] - a[i - 1]).count());
    std::sort(gaps.begin(), gaps.end());
    auto q = [&](double p) { return gaps.empty() ? 0.0 : gaps[static_cast<size_t>(p * (gaps.size() - 1))]; };
    printf("| %s | %zu | %.1f %% | %.1f ms | %.1f ms | %.1f ms | %ld |\n", load.name.c_str(), a.size(),
           sent ? 100.0 * a.size() / sent : 0.0, q(0.5), q(0.99), gaps.empty() ? 0.0 : gaps.back(), done.load());
    fflush(stdout);
  }
  runtime.Stop();
  server.Stop();
  return 0;
}
