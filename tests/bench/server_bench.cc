// The demo server with N WebSocket clients on loopback (default 1 and 100) for a few seconds:
// latency from a frame's arrival at the pipeline to its bytes read by a client (same process,
// same steady clock) and to its bytes handed to the kernel by the server (the measure),
// frames per client, pipeline drops and CPU use.
//   build/bin/myolive_server_bench [seconds] [clients…]
#include <sys/resource.h>

#include <algorithm>
#include <utility>  // Boost 1.74's awaitable.hpp needs std::exchange
#include <boost/asio.hpp>
#include <boost/beast.hpp>
#include <boost/beast/websocket.hpp>
#include <cstdio>
#include <cstdlib>
#include <thread>

#include "drivers/virtual_lab/live_source.h"
#include "server/api/server.h"
#include "server/models/model_loader.h"

namespace beast = boost::beast;
namespace websocket = beast::websocket;
namespace net = boost::asio;
using tcp = net::ip::tcp;
using namespace myolive;

struct Reader : std::enable_shared_from_this<Reader> {
  websocket::stream<tcp::socket> ws;
  beast::flat_buffer buf;
  std::vector<double> latency_us, pipeline_us;
  long frames = 0;
  bool record;
  Reader(net::io_context& ioc, uint16_t port, bool rec) : ws(ioc), record(rec) {
    tcp::resolver r(ioc);
    net::connect(ws.next_layer(), r.resolve("127.0.0.1", std::to_string(port)));
    ws.handshake("127.0.0.1", "/ws/live");
  }
  void Start() {
    ws.async_read(buf, [self = shared_from_this()](beast::error_code ec, size_t) {
      if (ec) return;
      const auto now = std::chrono::steady_clock::now();
      v1::ServerMessage m;
      if (m.ParseFromArray(self->buf.data().data(), static_cast<int>(self->buf.size())) &&
          m.has_frame()) {
        ++self->frames;
        if (self->record) self->pipeline_us.push_back(m.frame().timings().pipeline_us());
        if (self->record && m.frame().timings().pipeline_us() > 5000)
          printf("  slow frame %llu (%.2f s, state %d): pipeline %.0f µs = label %.0f + ekf %.0f + id %.0f + muscles %.0f (%u it)\n",
                 static_cast<unsigned long long>(m.frame().number()), m.frame().time(), m.frame().state(),
                 m.frame().timings().pipeline_us(), m.frame().timings().label_us(), m.frame().timings().ekf_us(),
                 m.frame().timings().id_us(), m.frame().timings().muscles_us(), m.frame().timings().muscle_iterations());
        if (self->record)
          self->latency_us.push_back(
              (std::chrono::duration_cast<std::chrono::nanoseconds>(now.time_since_epoch()).count() -
               static_cast<double>(m.frame().arrival_steady_ns())) / 1e3);
      }
      self->buf.consume(self->buf.size());
      self->Start();
    });
  }
};

static double CpuSeconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_utime.tv_sec + u.ru_stime.tv_sec + 1e-6 * (u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

int main(int argc, char** argv) {
  const double seconds = argc > 1 ? std::atof(argv[1]) : 10;
  std::vector<int> counts;
  for (int i = 2; i < argc; ++i) counts.push_back(std::atoi(argv[i]));
  if (counts.empty()) counts = {1, 100};
  const biomech::Model model = models::BuildModel(models::DefaultModelSpec());
  printf("clients  frames/client/s  read by client: median µs  p90 µs  p99 µs | sent (server): median µs  p99 µs | pipeline drops  CPU %%  realtime\n");
  for (int n : counts) {
    pipeline::TrackerOptions o;
    o.subject_mass = 70;
    pipeline::Runtime runtime(model, o, std::make_unique<vlab::LiveSource>(model), true);
    api::ServerOptions so;
    so.port = 0;
    if (const char* t = std::getenv("SERVER_THREADS")) so.threads = std::atoi(t);
    api::Server server(&runtime, so);
    const uint16_t port = server.Start();
    net::io_context ioc;
    std::vector<std::shared_ptr<Reader>> readers;
    for (int i = 0; i < n; ++i) readers.push_back(std::make_shared<Reader>(ioc, port, i == 0));
    for (auto& r : readers) r->Start();
    std::thread io([&] { ioc.run(); });
    runtime.Start([&server](std::shared_ptr<const std::string> m, auto arrival) { server.Broadcast(std::move(m), arrival); });
    std::this_thread::sleep_for(std::chrono::seconds(2));  // labeling and scaling, warm-up
    for (auto& r : readers) r->frames = 0;
    readers[0]->latency_us.clear();
    const double cpu0 = CpuSeconds();
    const auto t0 = std::chrono::steady_clock::now();
    std::this_thread::sleep_for(std::chrono::duration<double>(seconds));
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const double cpu = CpuSeconds() - cpu0;
    const v1::Status st = server.status();  // its send latencies: the last 8192 writes
    runtime.Stop();
    server.Stop();
    ioc.stop();
    io.join();
    std::vector<double> pu = readers[0]->pipeline_us;
    std::sort(pu.begin(), pu.end());
    if (!pu.empty())
      printf("  pipeline work per frame: median %.0f µs, p99 %.0f µs, max %.0f µs\n", pu[pu.size() / 2],
             pu[static_cast<size_t>(0.99 * (pu.size() - 1))], pu.back());
    std::vector<double> l = readers[0]->latency_us;
    std::sort(l.begin(), l.end());
    long total = 0;
    for (auto& r : readers) total += r->frames;
    auto q = [&](double p) { return l.empty() ? 0.0 : l[static_cast<size_t>(p * (l.size() - 1))]; };
    printf("%7d  %15.1f  %26.0f  %6.0f  %6.0f | %23.0f  %6.0f | %14llu  %5.0f  %s\n", n, total / wall / n, q(0.5),
           q(0.9), q(0.99), st.send_latency_median_us(), st.send_latency_p99_us(),
           static_cast<unsigned long long>(st.frames_dropped()), 100 * cpu / wall, st.realtime() ? "yes" : "no");
  }
  return 0;
}
