// `myolive natnet-emulate --from FILE [--version X.Y] [--rate HZ] [--loop] [--multicast]
//   [--command-port N] [--data-port N]` — a NatNet server on 127.0.0.1 streaming a C3D/TRC
// recording (labeled markers) or a capture's datagrams (.nndg), for clients and demos without
// Motive.
#include <csignal>
#include <iostream>
#include <thread>

#include "drivers/natnet/emulator.h"
#include "server/app/cli.h"

namespace myolive::app {
namespace {

std::atomic<bool> g_interrupted{false};

natnet::Version ParseVersion(const std::string& s) {
  natnet::Version v;
  if (std::sscanf(s.c_str(), "%d.%d", &v.major, &v.minor) != 2 || v.major < 2 || v.major > 4 ||
      v.minor < 0 || (v.major == 2 && v.minor < 5))
    throw UsageError("--version takes a NatNet version from 2.5 to 4.4, e.g. 3.0 (got '" + s + "')");
  return v;
}

}  // namespace

int RunNatNetEmulate(const std::vector<std::string>& argv) {
  const Args a(argv, {"--from", "--version", "--rate", "--command-port", "--data-port"}, {"--loop", "--multicast"});
  if (!a.positional.empty()) throw UsageError("unexpected argument '" + a.positional[0] + "'");
  if (!a.has("--from")) throw UsageError("natnet-emulate needs --from FILE (.c3d, .trc or .nndg)");
  natnet::EmulatorOptions o;
  o.version = ParseVersion(a.get("--version", "3.0"));
  o.loop = a.has("--loop");
  o.multicast = a.has("--multicast");
  o.command_port = static_cast<uint16_t>(a.integer("--command-port", natnet::kCommandPort, 1, 65535));
  o.data_port = static_cast<uint16_t>(a.integer("--data-port", natnet::kDataPort, 1, 65535));
  o.rate = a.number("--rate", o.rate, 0.001, 10000);
  natnet::Stream stream = natnet::StreamFromFile(a.get("--from"), o.version);
  const size_t frames = stream.frames.size();
  const double rate = o.rate > 0 ? o.rate : stream.rate;
  const natnet::Version v = stream.version;
  natnet::NatNetEmulator server(std::move(stream), o);
  std::cerr << "natnet-emulate: NatNet " << v.ToString() << " server on 127.0.0.1:" << server.command_port()
            << " (data " << server.data_port() << "), " << frames << " frames at " << rate << " Hz"
            << (o.loop ? ", looping" : "") << (o.multicast ? ", multicast to 239.255.42.99 on loopback" : "")
            << "; waiting for a client\n";
  std::signal(SIGINT, [](int) { g_interrupted = true; });
  std::signal(SIGTERM, [](int) { g_interrupted = true; });
  uint64_t reported = 0;
  bool said_connected = false;
  while (!g_interrupted) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    if (server.client_connected() && !said_connected) std::cerr << "natnet-emulate: client connected\n", said_connected = true;
    const uint64_t sent = server.frames_sent();
    if (sent / 1000 != reported / 1000) std::cerr << "natnet-emulate: " << sent << " frames sent\n";
    reported = sent;
    if (!o.loop && said_connected && sent >= frames) break;
  }
  server.Stop();
  std::cerr << "natnet-emulate: " << server.frames_sent() << " frames sent\n";
  return 0;
}

}  // namespace myolive::app
