// An OptiTrack NatNet client as the pipeline's camera source: on its own thread it connects
// (NAT_CONNECT → NAT_SERVERINFO, resent every second until a server answers), asks for the
// model definitions, then receives frames — on the multicast group's data port when the server
// says multicast, on its one command socket when unicast (sending NAT_KEEPALIVE every second) —
// parses them in the server's NatNet version and hands them to the pipeline through a bounded
// queue (the oldest dropped and counted when the pipeline falls behind). Frames stamped with
// the steady clock on arrival. Tested against our emulator only (no Motive here).
#pragma once

#include <atomic>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "drivers/natnet/natnet.h"
#include "server/pipeline/drop_oldest_queue.h"
#include "server/pipeline/frame_source.h"
#include "formats/opensim_files.h"

namespace myolive::natnet {

struct ClientOptions {
  std::string server = "127.0.0.1";
  uint16_t command_port = kCommandPort;
  std::string local = "0.0.0.0";  // interface for the multicast group
  files::UpAxis up = files::UpAxis::kY;  // Motive streams y-up unless set to z-up
  double nominal_rate = 100;  // Hz, reported until frames have been measured
  size_t queue = 64;
};

class NatNetSource : public pipeline::FrameSource {
 public:
  explicit NatNetSource(ClientOptions options);
  ~NatNetSource() override;
  std::string name() const override;
  double rate() const override;
  bool Next(pipeline::SourceFrame* frame) override;
  void Stop() override;
  pipeline::SourceStatus status() const override;
  // The server as it described itself (empty until connected).
  ServerInfo server_info() const;
  ModelDef model_def() const;

 private:
  struct Io;
  void Fail(const std::string& what);
  ClientOptions options_;
  std::unique_ptr<Io> io_;
  pipeline::DropOldestQueue<pipeline::SourceFrame> queue_;
  mutable std::mutex mu_;  // guards info_, def_, status_
  ServerInfo info_;
  ModelDef def_;
  pipeline::SourceStatus status_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

// Points of a frame in myolive's axes: every labeled-list marker that is not occluded (from 3.0
// the unlabeled ones travel there too), plus the legacy "other markers" before 3.0.
void FramePoints(const FrameOfData& f, Version v, files::UpAxis up, Eigen::Matrix3Xd* points);

}  // namespace myolive::natnet
