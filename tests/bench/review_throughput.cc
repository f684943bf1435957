// Review throughput on the archive (archive issue): a real PostgreSQL server (started here, as
// the tests do), a trial recorded by the demo lab server and pushed to it, and a review server
// on it; 20 clients fetch 2-s chunks of the trial's frames (Protobuf, as the review page does)
// from random places, one after another, for a while. Reports chunks per second and the
// latency of a chunk (median, p99).
//   build/bin/myolive_review_throughput [seconds, default 10] [clients, default 20] [workers, default 2] [sqlite]
#include <algorithm>
#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <thread>
#include <utility>  // Boost 1.74's awaitable.hpp needs std::exchange

#include <boost/asio.hpp>
#include <boost/beast.hpp>

#include "drivers/virtual_lab/live_source.h"
#include "server/api/server.h"
#include "server/models/model_loader.h"
#include "storage/archive.h"
#include "storage/recorder.h"
#include "storage/trials.h"
#include "storage/users.h"
#include "tests/storage/postgres_server.h"

namespace beast = boost::beast;
namespace http = beast::http;
namespace net = boost::asio;
using tcp = net::ip::tcp;
using Clock = std::chrono::steady_clock;
using namespace myolive;

namespace {

// A keep-alive HTTP client.
struct Client {
  net::io_context ioc;
  beast::tcp_stream s{ioc};
  beast::flat_buffer b;
  explicit Client(uint16_t port) { s.connect(tcp::endpoint(net::ip::make_address("127.0.0.1"), port)); }
  int Request(http::verb verb, const std::string& target, const std::string& body, const std::string& cookie,
              size_t* bytes = nullptr, std::string* set_cookie = nullptr) {
    http::request<http::string_body> req{verb, target, 11};
    req.set(http::field::host, "127.0.0.1");
    req.keep_alive(true);
    if (!cookie.empty()) req.set(http::field::cookie, cookie);
    req.body() = body;
    req.prepare_payload();
    http::write(s, req);
    // The body read into one reused buffer and counted (a browser's work is not the server's).
    http::response_parser<http::buffer_body> p;
    p.body_limit(std::numeric_limits<uint64_t>::max());
    http::read_header(s, b, p);
    size_t n = 0;
    while (!p.is_done()) {
      p.get().body().data = chunk_, p.get().body().size = sizeof chunk_;
      beast::error_code ec;
      http::read(s, b, p, ec);
      if (ec && ec != http::error::need_buffer) throw beast::system_error(ec);
      n += sizeof chunk_ - p.get().body().size;
    }
    if (bytes) *bytes = n;
    if (set_cookie) *set_cookie = std::string(p.get()[http::field::set_cookie]);
    return p.get().result_int();
  }
  char chunk_[1 << 16];
};

std::string Login(uint16_t port, const std::string& name, const std::string& password) {
  Client c(port);
  std::string set_cookie;
  if (c.Request(http::verb::post, "/api/v1/login", "{\"name\":\"" + name + "\",\"password\":\"" + password + "\"}", "",
                nullptr, &set_cookie) != 200)
    throw std::runtime_error("login failed");
  return set_cookie.substr(0, set_cookie.find(';'));
}

}  // namespace

int main(int argc, char** argv) {
  const double seconds = argc > 1 ? std::atof(argv[1]) : 10;
  const int clients = argc > 2 ? std::atoi(argv[2]) : 20;
  const int workers = argc > 3 ? std::atoi(argv[3]) : 2;
  testing::PostgresServer* pg = testing::PostgresServer::Get();
  if (!pg) {
    fprintf(stderr, "%s\n", testing::PostgresServer::missing());
    return 1;
  }
  const std::string archive_at = pg->NewDatabase("bench");
  const biomech::Model model = models::BuildModel(models::DefaultModelSpec());
  const std::string lab_file = (std::filesystem::temp_directory_path() / "myolive_review_lab.sqlite").string();
  for (const char* ext : {"", "-wal", "-shm"}) std::filesystem::remove(lab_file + ext);
  const double record_s = 20;
  int64_t trial = 0;
  {  // the lab: the demo, recorded for record_s
    storage::Database db(lab_file);
    storage::AddUser(db, "op", storage::Role::kOperator, "operator-password");
    storage::Recorder recorder(lab_file);
    pipeline::TrackerOptions o;
    o.subject_mass = 70;
    pipeline::Runtime runtime(model, o, std::make_unique<vlab::LiveSource>(model), true);
    runtime.SetRecord([&recorder](const v1::RawFrame& raw, std::shared_ptr<const std::string> m) { recorder.Push(raw, std::move(m)); });
    api::ServerOptions so;
    so.port = 0, so.db = &db, so.recorder = &recorder;
    api::Server server(&runtime, so);
    const uint16_t port = server.Start();
    runtime.Start([&server](std::shared_ptr<const std::string> m, auto arrival) { server.Broadcast(std::move(m), arrival); });
    const std::string cookie = Login(port, "op", "operator-password");
    std::this_thread::sleep_for(std::chrono::seconds(3));  // tracking
    printf("recording %.0f s of the demo…\n", record_s);
    Client c(port);
    c.Request(http::verb::post, "/api/v1/live/commands", R"({"startRecording":{"trialName":"walk"}})", cookie);
    std::this_thread::sleep_for(std::chrono::duration<double>(record_s));
    c.Request(http::verb::post, "/api/v1/live/commands", R"({"stopRecording":{}})", cookie);
    runtime.Stop();
    server.Stop();
  }
  {
    storage::Database lab(lab_file), archive(archive_at);
    storage::AddUser(archive, "rita", storage::Role::kReviewer, "reviewer-password");
    const auto t0 = Clock::now();
    trial = storage::PushTrial(lab, archive, storage::PendingPushes(lab).at(0));
    printf("pushed to the archive in %.2f s: %llu frames\n", std::chrono::duration<double>(Clock::now() - t0).count(),
           static_cast<unsigned long long>(storage::GetTrial(archive, trial)->frames()));
  }
  // For comparison: the same review server on the lab's SQLite file (argument "sqlite").
  const bool on_sqlite = argc > 4 && std::string(argv[4]) == "sqlite";
  if (on_sqlite) {
    storage::Database lab(lab_file);
    storage::AddUser(lab, "rita", storage::Role::kReviewer, "reviewer-password");
    trial = storage::ListTrials(lab, {}).trials(0).id();
  }
  storage::Database db(on_sqlite ? lab_file : archive_at);
  printf("review server on %s\n", on_sqlite ? "the lab's SQLite file" : "the PostgreSQL archive");
  api::ServerOptions so;
  so.port = 0, so.db = &db, so.review_model = &model, so.workers = workers;
  so.threads = argc > 5 ? std::atoi(argv[5]) : 1;
  so.max_waiting_requests = 256;
  api::Server review(nullptr, so);
  const uint16_t port = review.Start();
  const std::string cookie = Login(port, "rita", "reviewer-password");
  const double length = storage::GetTrial(db, trial)->ended() - storage::GetTrial(db, trial)->started();
  const double start = storage::GetTrial(db, trial)->started();
  std::atomic<bool> stop{false};
  std::atomic<long> chunks{0}, failures{0};
  std::atomic<long long> bytes{0};
  std::mutex mu;
  std::vector<double> latencies;
  std::vector<std::thread> threads;
  const auto t0 = Clock::now();
  for (int i = 0; i < clients; ++i)
    threads.emplace_back([&, i] {
      std::mt19937 rng(i);
      std::uniform_real_distribution<double> at(0, std::max(0.0, length - 2));
      Client c(port);
      std::vector<double> mine;
      while (!stop) {
        const double from = start + at(rng);
        char target[160];
        std::snprintf(target, sizeof target, "/api/v1/trials/%lld/frames?from=%.3f&to=%.3f&format=protobuf",
                      static_cast<long long>(trial), from, from + 2);
        size_t n = 0;
        const auto r0 = Clock::now();
        const int status = c.Request(http::verb::get, target, "", cookie, &n);
        if (stop) break;
        if (status == 200 && n > 0) {
          ++chunks, bytes += static_cast<long long>(n);
          mine.push_back(std::chrono::duration<double, std::milli>(Clock::now() - r0).count());
        } else {
          ++failures;
        }
      }
      std::lock_guard<std::mutex> lock(mu);
      latencies.insert(latencies.end(), mine.begin(), mine.end());
    });
  std::this_thread::sleep_for(std::chrono::duration<double>(seconds));
  stop = true;
  const double elapsed = std::chrono::duration<double>(Clock::now() - t0).count();
  for (auto& t : threads) t.join();
  std::sort(latencies.begin(), latencies.end());
  auto q = [&](double p) { return latencies.empty() ? 0.0 : latencies[static_cast<size_t>(p * (latencies.size() - 1))]; };
  printf("\n%d clients, %d workers, %.0f s: %.1f chunks/s of 2 s (%ld chunks, %ld failed, %.1f MB/s); "
         "chunk latency median %.1f ms, p99 %.1f ms\n",
         clients, workers, elapsed, chunks / elapsed, chunks.load(), failures.load(), bytes / elapsed / 1e6, q(0.5), q(0.99));
  review.Stop();
  return 0;
}
