#include "drivers/natnet/emulator.h"

#include <boost/asio.hpp>
#include <chrono>
#include <cstring>

#include "drivers/replay/c3d_trial.h"
#include "formats/c3d.h"

namespace myolive::natnet {

namespace asio = boost::asio;
using asio::ip::udp;

Stream StreamFromMarkers(const files::MarkerTable& t, Version v, const std::string& set) {
  Stream s;
  s.version = v;
  s.rate = t.rate;
  s.model.marker_sets.push_back({set, t.names});
  FrameOfData f;
  f.marker_sets.resize(1);
  f.marker_sets[0].name = set;
  for (int fr = 0; fr < t.num_frames(); ++fr) {
    f.frame_number = fr + 1;
    f.timestamp = t.time[fr];
    f.marker_sets[0].markers.clear();
    f.labeled_markers.clear();
    for (int m = 0; m < t.num_markers(); ++m) {
      const Eigen::Vector3d p = t.xyz.row(fr).segment<3>(3 * m).transpose();
      LabeledMarker lm;
      lm.id = 1 << 16 | (m + 1);
      lm.size = 0.014f;
      if (p.allFinite()) {
        lm.position = files::ToFileAxes(p, files::UpAxis::kY).cast<float>();
        lm.params = 0x02 | 0x04 | 0x08;
      } else {
        lm.params = 0x01 | 0x08;  // occluded
      }
      f.marker_sets[0].markers.push_back(lm.position);
      f.labeled_markers.push_back(lm);
    }
    s.frames.push_back(EncodeFrame(f, v));
  }
  return s;
}

Stream StreamFromFile(const std::string& path, Version v) {
  const std::string ext = files::LowerExtension(path);
  if (ext == ".c3d") return StreamFromMarkers(replay::ToTrial(files::ReadC3dFile(path)).markers, v);
  if (ext == ".trc") return StreamFromMarkers(files::ReadTrcFile(path), v);
  if (ext != ".nndg") throw files::FormatError(path + ": natnet-emulate reads .c3d, .trc or .nndg");
  const std::string b = files::ReadBinaryFile(path);
  if (b.compare(0, 8, "NNDG0001") != 0) throw files::FormatError(path + ": not an NNDG0001 capture");
  Stream s;
  std::vector<double> stamps;
  size_t at = 8;
  while (at + 24 <= b.size()) {
    uint64_t t_us;
    uint32_t n;
    std::memcpy(&t_us, b.data() + at, 8);
    std::memcpy(&n, b.data() + at + 20, 4);
    at += 24;
    if (n > b.size() - at) throw files::FormatError(path + ": truncated record at byte " + std::to_string(at));
    const std::string d = b.substr(at, n);
    at += n;
    try {
      const Header h = ReadHeader(d);
      if (h.id == kServerInfo) s.version = ParseServerInfo(d).natnet();
      if (h.id == kModelDef) s.model = ParseModelDef(d, s.version);
      if (h.id == kFrameOfData) s.frames.push_back(d), stamps.push_back(t_us * 1e-6);
    } catch (const ParseError& e) {
      throw files::FormatError(path + ": " + e.what());
    }
  }
  if (stamps.size() >= 2) s.rate = (stamps.size() - 1) / (stamps.back() - stamps.front());
  return s;
}

struct NatNetEmulator::Io {
  asio::io_context io;
  udp::socket command{io}, data{io};
  std::mutex mu;
  udp::endpoint client;
};

NatNetEmulator::NatNetEmulator(Stream stream, EmulatorOptions options)
    : stream_(std::move(stream)), options_(options), io_(std::make_unique<Io>()) {
  const auto loopback = asio::ip::address_v4::loopback();
  io_->command.open(udp::v4());
  io_->command.bind(udp::endpoint(loopback, options_.command_port));
  io_->data.open(udp::v4());
  if (options_.multicast) {  // the client binds the same port on any address to join the group
    io_->data.set_option(asio::socket_base::reuse_address(true));
    io_->data.set_option(asio::ip::multicast::outbound_interface(loopback));
    io_->data.set_option(asio::ip::multicast::enable_loopback(true));
  }
  io_->data.bind(udp::endpoint(loopback, options_.data_port));
  command_port_ = io_->command.local_endpoint().port();
  data_port_ = io_->data.local_endpoint().port();
  server_ = std::thread([this] { Serve(); });
  sender_ = std::thread([this] { Send(); });
}

NatNetEmulator::~NatNetEmulator() { Stop(); }

void NatNetEmulator::Serve() {
  std::array<char, 65536> buf;
  ServerInfo info;
  info.sender.name = "myolive natnet-emulate";
  info.sender.natnet_version[0] = static_cast<uint8_t>(stream_.version.major);
  info.sender.natnet_version[1] = static_cast<uint8_t>(stream_.version.minor);
  info.has_connection_info = stream_.version.major >= 3;
  info.clock_frequency = 1000000;
  info.data_port = data_port_;
  info.multicast = options_.multicast;
  const std::string hello = EncodeServerInfo(info);
  const std::string model = EncodeModelDef(stream_.model, stream_.version);
  while (!stop_) {
    udp::endpoint from;
    boost::system::error_code ec;
    const size_t n = io_->command.receive_from(asio::buffer(buf), from, 0, ec);
    if (ec) break;  // closed by Stop()
    if (!from.address().is_loopback()) continue;  // 127.0.0.1 only
    try {
      const Header h = ReadHeader(std::string_view(buf.data(), n));
      if (h.id == kConnect) {
        {
          std::lock_guard<std::mutex> lock(io_->mu);
          io_->client = from;
        }
        connected_ = true;
        io_->command.send_to(asio::buffer(hello), from, 0, ec);
      } else if (h.id == kRequestModelDef) {
        io_->command.send_to(asio::buffer(model), from, 0, ec);
      } else if (h.id == kDisconnect) {
        connected_ = false;
      }
    } catch (const ParseError&) {  // not NatNet: ignored, as Motive does
    }
  }
}

void NatNetEmulator::Send() {
  using Clock = std::chrono::steady_clock;
  const double rate = options_.rate > 0 ? options_.rate : stream_.rate;
  const auto period = std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(1.0 / rate));
  while (!stop_ && !connected_) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  Clock::time_point next = Clock::now();
  size_t i = 0;
  while (!stop_ && !stream_.frames.empty()) {
    if (i == stream_.frames.size()) {
      if (!options_.loop) break;
      i = 0;
    }
    std::this_thread::sleep_until(next);
    next += period;
    udp::endpoint client;
    if (options_.multicast) {
      client = udp::endpoint(asio::ip::make_address(kMulticastGroup), data_port_);
    } else {
      std::lock_guard<std::mutex> lock(io_->mu);
      client = io_->client;
    }
    boost::system::error_code ec;
    io_->data.send_to(asio::buffer(stream_.frames[i++]), client, 0, ec);
    if (!ec) ++sent_;
  }
  done_ = true;
}

void NatNetEmulator::Wait() {
  while (!done_ && !stop_) std::this_thread::sleep_for(std::chrono::milliseconds(10));
}

void NatNetEmulator::Stop() {
  if (stop_.exchange(true)) return;
  // Wake the blocking receive with a datagram of our own (closing does not, on Linux).
  boost::system::error_code ec;
  io_->data.send_to(asio::buffer("x", 1), io_->command.local_endpoint(ec), 0, ec);
  if (server_.joinable()) server_.join();
  io_->command.close(ec);
  if (sender_.joinable()) sender_.join();
  io_->data.close(ec);
}

}  // namespace myolive::natnet
