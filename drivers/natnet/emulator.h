// A NatNet server for tests and demos, on 127.0.0.1 only: answers NAT_CONNECT with
// NAT_SERVERINFO (its NatNet version; unicast, or multicast on the loopback interface),
// NAT_REQUEST_MODELDEF with the marker set, and streams NAT_FRAMEOFDATA from a socket bound to its
// data port (as libNatNet expects) to the connected client or the group, paced at the
// recording's rate (or a given one), optionally in a loop.
// Frames come from a C3D or TRC recording (labeled markers, Motive's y-up metres) or are the
// datagrams of a capture (.nndg), replayed byte for byte in their own version.
#pragma once

#include <atomic>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "drivers/natnet/natnet.h"
#include "formats/opensim_files.h"

namespace myolive::natnet {

struct EmulatorOptions {
  uint16_t command_port = kCommandPort;  // 0: any free port (tests)
  uint16_t data_port = kDataPort;
  Version version{3, 0};  // for recordings; a capture keeps its own
  double rate = 0;        // Hz; 0: the recording's
  bool loop = false;
  // Frames to the multicast group 239.255.42.99 on the loopback interface (as Motive's default
  // multicast mode), instead of unicast to the connected client.
  bool multicast = false;
};

struct Stream {
  std::vector<std::string> frames;  // whole NAT_FRAMEOFDATA datagrams
  ModelDef model;
  Version version;
  double rate = 100;
};

// Frames of a marker table (myolive axes) as labeled markers of one marker set, in `v`'s layout;
// missing markers are sent occluded.
Stream StreamFromMarkers(const files::MarkerTable& t, Version v, const std::string& set = "all");
// A .c3d, .trc or .nndg file.
Stream StreamFromFile(const std::string& path, Version v);

class NatNetEmulator {
 public:
  NatNetEmulator(Stream stream, EmulatorOptions options);
  ~NatNetEmulator();
  uint16_t command_port() const { return command_port_; }
  uint16_t data_port() const { return data_port_; }
  uint64_t frames_sent() const { return sent_; }
  bool client_connected() const { return connected_; }
  // Blocks until the stream has been sent (never with loop) or Stop().
  void Wait();
  void Stop();

 private:
  void Serve();
  void Send();
  struct Io;
  Stream stream_;
  EmulatorOptions options_;
  std::unique_ptr<Io> io_;
  uint16_t command_port_ = 0, data_port_ = 0;
  std::atomic<uint64_t> sent_{0};
  std::atomic<bool> connected_{false}, stop_{false}, done_{false};
  std::thread server_, sender_;
};

}  // namespace myolive::natnet
