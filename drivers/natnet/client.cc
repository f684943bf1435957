#include "drivers/natnet/client.h"

#include <array>
#include <boost/asio.hpp>
#include <chrono>

namespace myolive::natnet {

namespace asio = boost::asio;
using asio::ip::udp;
using Clock = std::chrono::steady_clock;

void FramePoints(const FrameOfData& f, Version v, files::UpAxis up, Eigen::Matrix3Xd* points) {
  int n = 0;
  for (const LabeledMarker& m : f.labeled_markers) n += !m.occluded();
  if (v.major < 3) n += static_cast<int>(f.other_markers.size());
  points->resize(3, n);
  int k = 0;
  for (const LabeledMarker& m : f.labeled_markers)
    if (!m.occluded()) points->col(k++) = files::FromFileAxes(m.position.cast<double>(), up);
  if (v.major < 3)
    for (const Eigen::Vector3f& p : f.other_markers) points->col(k++) = files::FromFileAxes(p.cast<double>(), up);
}

struct NatNetSource::Io {
  asio::io_context io;
  udp::socket command{io}, data{io};
  udp::endpoint server, from_command, from_data;
  asio::steady_timer timer{io};
  std::array<char, 65536> command_buffer, data_buffer;
  bool connected = false;
  Clock::time_point last_frame;
  Version version;
  FrameOfData frame;
  // Rate: frames counted per one-second window.
  Clock::time_point window_start = Clock::now();
  uint64_t window_frames = 0;
};

NatNetSource::NatNetSource(ClientOptions o)
    : options_(std::move(o)), io_(std::make_unique<Io>()), queue_(options_.queue) {
  status_.connected = false;
  io_->server = udp::endpoint(asio::ip::make_address(options_.server), options_.command_port);
  io_->command.open(udp::v4());
  io_->command.bind(udp::endpoint(udp::v4(), 0));

  auto send = [this](MessageId id, const std::string& bytes) {
    boost::system::error_code ec;
    io_->command.send_to(asio::buffer(bytes), io_->server, 0, ec);
    if (ec) Fail(std::string("sending message ") + std::to_string(id) + ": " + ec.message());
  };
  auto connect = [send] {
    Sender me;
    me.name = "myolive";
    me.natnet_version[0] = 4, me.natnet_version[1] = 1;
    send(kConnect, EncodeConnect(me));
  };
  auto handle = [this, send](std::string_view d) {
    Io& s = *io_;
    try {
      const Header h = ReadHeader(d);
      if (h.id == kServerInfo) {
        const ServerInfo info = ParseServerInfo(d);
        const bool first = !s.connected;
        s.version = info.natnet();
        s.connected = true;
        s.last_frame = Clock::now();
        {
          std::lock_guard<std::mutex> lock(mu_);
          info_ = info;
          status_.connected = true;
        }
        if (first) {
          send(kRequestModelDef, EncodeMessage(kRequestModelDef));
          if (info.has_connection_info && info.multicast && !s.data.is_open()) {
            const auto group = asio::ip::address_v4({info.multicast_group[0], info.multicast_group[1],
                                                     info.multicast_group[2], info.multicast_group[3]});
            s.data.open(udp::v4());
            s.data.set_option(asio::socket_base::reuse_address(true));
            s.data.bind(udp::endpoint(udp::v4(), info.data_port));
            s.data.set_option(asio::ip::multicast::join_group(group, asio::ip::make_address_v4(options_.local)));
          }
        }
      } else if (h.id == kModelDef && s.connected) {
        ModelDef def = ParseModelDef(d, s.version);
        std::lock_guard<std::mutex> lock(mu_);
        def_ = std::move(def);
      } else if (h.id == kFrameOfData && s.connected) {
        const Clock::time_point now = Clock::now();
        ParseFrame(d, s.version, &s.frame);
        pipeline::SourceFrame f;
        f.time = s.frame.timestamp;
        f.arrival = now;
        FramePoints(s.frame, s.version, options_.up, &f.points);
        s.last_frame = now;
        ++s.window_frames;
        const double window = std::chrono::duration<double>(now - s.window_start).count();
        {  // counted before it is handed over, so a reader that has it sees it counted
          std::lock_guard<std::mutex> lock(mu_);
          ++status_.frames;
          status_.connected = true;
          if (window >= 1.0) {
            status_.rate = s.window_frames / window;
            s.window_frames = 0;
            s.window_start = now;
          }
        }
        queue_.Push(std::move(f));
      }
    } catch (const std::exception& e) {
      Fail(e.what());
    }
  };
  // Receive loops on both sockets (the data one opens once a multicast server is known).
  auto receive = std::make_shared<std::function<void(udp::socket*, std::array<char, 65536>*, udp::endpoint*)>>();
  *receive = [this, handle, receive](udp::socket* sock, std::array<char, 65536>* buf, udp::endpoint* from) {
    sock->async_receive_from(asio::buffer(*buf), *from, [=, this](boost::system::error_code ec, size_t n) {
      if (stop_) return;
      if (!ec) handle(std::string_view(buf->data(), n));
      else if (ec != asio::error::operation_aborted) Fail("receive: " + ec.message());
      if (ec != asio::error::operation_aborted) (*receive)(sock, buf, from);
    });
  };
  // Once a second: connect until a server answers, keep a unicast connection alive, notice a
  // server that went quiet, start the data socket's loop once it is open.
  auto tick = std::make_shared<std::function<void()>>();
  *tick = [this, connect, send, tick, receive, data_started = false]() mutable {
    Io& s = *io_;
    if (!s.connected) {
      connect();
    } else {
      if (s.data.is_open() && !data_started) (*receive)(&s.data, &s.data_buffer, &s.from_data), data_started = true;
      bool multicast;
      {
        std::lock_guard<std::mutex> lock(mu_);
        multicast = info_.has_connection_info && info_.multicast;
      }
      if (!multicast) send(kKeepAlive, EncodeMessage(kKeepAlive));
      if (Clock::now() - s.last_frame > std::chrono::seconds(2)) {
        s.connected = false;
        std::lock_guard<std::mutex> lock(mu_);
        status_.connected = false;
        status_.rate = 0;
      }
    }
    s.timer.expires_after(std::chrono::milliseconds(s.connected ? 1000 : 250));
    s.timer.async_wait([this, tick](boost::system::error_code ec) {
      if (!ec && !stop_) (*tick)();
    });
  };
  thread_ = std::thread([this, tick, receive] {
    (*receive)(&io_->command, &io_->command_buffer, &io_->from_command);
    (*tick)();
    io_->io.run();
  });
}

NatNetSource::~NatNetSource() { Stop(); }

void NatNetSource::Fail(const std::string& what) {
  std::lock_guard<std::mutex> lock(mu_);
  ++status_.errors;
  status_.last_error = what;
}

std::string NatNetSource::name() const {
  return "NatNet " + options_.server + ":" + std::to_string(options_.command_port);
}

double NatNetSource::rate() const {
  std::lock_guard<std::mutex> lock(mu_);
  return status_.rate > 0 ? status_.rate : options_.nominal_rate;
}

bool NatNetSource::Next(pipeline::SourceFrame* frame) {
  while (!stop_)
    if (queue_.Pop(frame, std::chrono::milliseconds(100))) return true;
  return false;
}

void NatNetSource::Stop() {
  if (stop_.exchange(true)) return;
  queue_.Close();
  asio::post(io_->io, [this] {
    boost::system::error_code ec;
    io_->timer.cancel();
    io_->command.close(ec);
    if (io_->data.is_open()) io_->data.close(ec);
    io_->io.stop();
  });
  if (thread_.joinable()) thread_.join();
}

pipeline::SourceStatus NatNetSource::status() const {
  std::lock_guard<std::mutex> lock(mu_);
  pipeline::SourceStatus s = status_;
  s.drops = queue_.dropped();
  return s;
}

ServerInfo NatNetSource::server_info() const {
  std::lock_guard<std::mutex> lock(mu_);
  return info_;
}

ModelDef NatNetSource::model_def() const {
  std::lock_guard<std::mutex> lock(mu_);
  return def_;
}

}  // namespace myolive::natnet
