// `myolive serve [--demo] [--port N] [--bind ADDRESS]`
#include <csignal>
#include <filesystem>
#include <iostream>
#include <thread>

#include "drivers/virtual_lab/live_source.h"
#include "server/api/server.h"
#include "server/app/cli.h"
#include "server/models/model_loader.h"

namespace myolive::app {

namespace {
std::atomic<bool> g_stop{false};
extern "C" void OnSignal(int) { g_stop = true; }
}  // namespace

int RunServe(const std::vector<std::string>& argv) {
  const Args a(argv, {"--port", "--bind", "--config", "--db", "--web-root"}, {"--demo"});
  if (!a.positional.empty()) throw UsageError("unexpected argument '" + a.positional[0] + "'");
  if (!a.has("--demo"))
    throw UsageError("only `serve --demo` exists so far (real sources and --config come with the "
                     "server and drivers issues)");
  api::ServerOptions so;
  so.port = static_cast<uint16_t>(std::stoi(a.get("--port", "8080")));
  so.bind = a.get("--bind", "127.0.0.1");
  if (so.bind != "127.0.0.1" && so.bind != "::1" && so.bind != "localhost")
    throw UsageError("--demo serves without login, so only on the loopback address");
  if (so.bind == "localhost") so.bind = "127.0.0.1";
  so.web_root = a.get("--web-root", MYOLIVE_WEB_DIST);
  if (!std::filesystem::is_regular_file(std::filesystem::path(so.web_root) / "index.html")) {
    std::cerr << "serve: no web client at " << so.web_root
              << " (build it with deploy/build.sh); serving a minimal page\n";
    so.web_root.clear();
  }
  const biomech::Model reference = models::BuildModel(models::DefaultModelSpec());
  std::cerr << "serve: generating the demo's virtual-lab takes…\n";
  pipeline::TrackerOptions to;
  to.subject_mass = 70;
  pipeline::Runtime runtime(reference, to, std::make_unique<vlab::LiveSource>(reference), true);
  api::Server server(&runtime, so);
  const uint16_t port = server.Start();
  runtime.Start([&server](std::shared_ptr<const std::string> m) { server.Broadcast(std::move(m)); });
  std::cerr << "serve: demo mode — serving WITHOUT login on http://" << so.bind << ":" << port
            << "/ (loopback only); live frames at ws://" << so.bind << ":" << port
            << "/ws/live. Ctrl-C stops.\n";
  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);
  while (!g_stop) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  std::cerr << "serve: stopping\n";
  runtime.Stop();
  server.Stop();
  return 0;
}

}  // namespace myolive::app
