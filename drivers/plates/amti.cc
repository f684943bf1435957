#include "drivers/plates/amti.h"

#include <utility>  // before Boost 1.74's asio: its awaitable.hpp uses std::exchange
#include <boost/asio.hpp>
#include <chrono>
#include <cstdlib>
#include <stdexcept>

namespace myolive::amti {

namespace asio = boost::asio;

uint8_t RateCommand(int hz) {
  switch (hz) {
    case 50: return 0x72;
    case 100: return 0x66;
    case 200: return 0x76;
    default: throw std::invalid_argument("AMTI serial rate must be 50, 100 or 200 Hz, not " + std::to_string(hz));
  }
}

int BaudRate(int hz) {
  RateCommand(hz);
  return hz == 50 ? 57600 : 115200;
}

Decoder::Decoder(int plates) : plates_(plates) {
  if (plates != 1 && plates != 2) throw std::invalid_argument("AMTI: 1 or 2 plates");
}

void Decoder::Feed(const uint8_t* bytes, size_t n, const std::function<void(const RawSample&)>& on_sample) {
  for (size_t i = 0; i < n; ++i) {
    const uint8_t b = bytes[i];
    if (!have_low_) {
      low_ = b, have_low_ = true;
      continue;
    }
    const uint16_t word = static_cast<uint16_t>(low_ | b << 8);
    have_low_ = false;
    const int nibble = word >> 12, channel = word_ % kChannels;
    const bool valid = nibble == channel || (channel == 0 && nibble == 0xF);
    if (!valid) {
      if (synced_) ++resyncs_, synced_ = false, phase_unknown_ = plates_ == 2;
      if (word_ == 0 && nibble >= 1 && nibble < kChannels) continue;  // aligned, mid-sample: skip the word
      word_ = 0;
      low_ = b, have_low_ = true;  // slide by one byte
      continue;
    }
    cur_.counts[word_ / kChannels][channel] = (word & 0x0fff) - 2048;
    if (word_ == 0) cur_.trigger = nibble == 0xF;
    ++word_;
    if (word_ == kChannels && phase_unknown_) {
      // Which plate was that group? The one whose last counts it is nearer.
      phase_unknown_ = false;
      long d0 = 0, d1 = 0;
      for (int c = 0; c < kChannels; ++c) {
        d0 += std::abs(cur_.counts[0][c] - last_.counts[0][c]);
        d1 += std::abs(cur_.counts[0][c] - last_.counts[1][c]);
      }
      if (d1 < d0) {  // plate 2: its sample is incomplete, the next group starts one
        word_ = 0;
        continue;
      }
    }
    if (word_ == kChannels * plates_) {
      word_ = 0;
      synced_ = true;
      ++samples_;
      last_ = cur_;
      on_sample(cur_);
    }
  }
}

std::string EncodeSample(const RawSample& s, int plates) {
  std::string out;
  for (int p = 0; p < plates; ++p)
    for (int c = 0; c < kChannels; ++c) {
      const int nibble = c == 0 && s.trigger ? 0xF : c;
      const uint16_t word = static_cast<uint16_t>(nibble << 12 | ((s.counts[p][c] + 2048) & 0x0fff));
      out.push_back(static_cast<char>(word & 0xff));
      out.push_back(static_cast<char>(word >> 8));
    }
  return out;
}

biomech::PlateSample ToSample(const PlateConfig& plate, const std::array<int, kChannels>& counts) {
  Eigen::Matrix<double, 12, 1> c;
  for (int k = 0; k < kChannels; ++k) c[k] = counts[k];
  const Eigen::Matrix<double, 6, 1> w = plate.calibration * c;  // the load on the plate
  const Eigen::Matrix3d R = biomech::CalcPlateFrame(plate.geometry).R_WP;
  biomech::PlateSample s;
  s.f_W = -(R * w.head<3>());
  s.n_WO = -(R * w.tail<3>());
  return s;
}

struct SerialPlates::Io {
  asio::io_context io;
  asio::serial_port port{io};

  // Up to cap bytes within `timeout` seconds (0 when nothing came).
  size_t ReadSome(uint8_t* buf, size_t cap, double timeout) {
    size_t got = 0;
    bool done = false;
    boost::system::error_code err;
    port.async_read_some(asio::buffer(buf, cap), [&](boost::system::error_code ec, size_t n) {
      err = ec, got = n, done = true;
    });
    io.restart();
    io.run_for(std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::duration<double>(timeout)));
    if (!done) {
      boost::system::error_code ignored;
      port.cancel(ignored);
      io.restart();
      io.run();
    }
    if (err && err != asio::error::operation_aborted) throw std::runtime_error("serial read: " + err.message());
    return err ? 0 : got;
  }
  void Write(uint8_t b) { asio::write(port, asio::buffer(&b, 1)); }
  // Reads until a byte for which accept() is true; returns it and leaves what followed in `rest`.
  template <class F>
  uint8_t WaitFor(F accept, double timeout, const char* what, std::string* rest) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout);
    uint8_t buf[512];
    while (std::chrono::steady_clock::now() < end) {
      const double left = std::chrono::duration<double>(end - std::chrono::steady_clock::now()).count();
      const size_t n = ReadSome(buf, sizeof buf, std::max(left, 0.001));
      for (size_t i = 0; i < n; ++i)
        if (accept(buf[i])) {
          rest->assign(reinterpret_cast<const char*>(buf + i + 1), n - i - 1);
          return buf[i];
        }
    }
    throw std::runtime_error(std::string("AMTI: no ") + what + " within " + std::to_string(timeout) + " s");
  }
};

SerialPlates::SerialPlates(SerialOptions options, std::vector<PlateConfig> plates)
    : options_(std::move(options)), plates_(std::move(plates)), io_(std::make_unique<Io>()) {
  const uint8_t rate_byte = RateCommand(options_.rate);
  if (plates_.size() != 1 && plates_.size() != 2) throw std::invalid_argument("AMTI: configure 1 or 2 plates");
  Io& s = *io_;
  boost::system::error_code ec;
  s.port.open(options_.port, ec);
  if (ec) throw std::runtime_error("AMTI: cannot open " + options_.port + ": " + ec.message());
  s.port.set_option(asio::serial_port_base::baud_rate(BaudRate(options_.rate)));
  s.port.set_option(asio::serial_port_base::character_size(8));
  s.port.set_option(asio::serial_port_base::parity(asio::serial_port_base::parity::none));
  s.port.set_option(asio::serial_port_base::stop_bits(asio::serial_port_base::stop_bits::one));
  s.port.set_option(asio::serial_port_base::flow_control(asio::serial_port_base::flow_control::none));
  // stop, let it settle, drop whatever was in flight
  s.Write(kStop);
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  uint8_t junk[512];
  while (s.ReadSome(junk, sizeof junk, 0.05) > 0) {
  }
  std::string rest;
  s.Write(rate_byte);
  s.WaitFor([&](uint8_t b) { return b == rate_byte; }, 1.0, "echo of the rate command", &rest);
  s.Write(kAutoZero);
  const uint8_t zero = s.WaitFor([](uint8_t b) { return b == kZeroAckOne || b == kZeroAckTwo; },
                                 options_.zero_timeout, "auto-zero acknowledgement", &rest);
  const int found = zero == kZeroAckTwo ? 2 : 1;
  if (found != static_cast<int>(plates_.size()))
    throw std::runtime_error("AMTI: the amplifier reports " + std::to_string(found) + " plate(s), " +
                             std::to_string(plates_.size()) + " configured");
  s.Write(kStart);
  s.WaitFor([](uint8_t b) { return b == kStartAckOne || b == kStartAckTwo; }, 1.0, "start acknowledgement", &rest);
  buffer_ = std::make_shared<plates::PlateBuffer>(found);
  // The wire time of one sample: 24 bytes per plate, 10 bits a byte.
  const double transmission = 24.0 * found * 10 / BaudRate(options_.rate);
  thread_ = std::thread([this, rest, found, transmission] {
    Decoder decoder(found);
    plates::SampleClock clock(options_.rate, transmission);
    std::array<biomech::PlateSample, 2> out;
    uint64_t n = 0;
    double arrival = 0;
    const auto on_sample = [&](const RawSample& raw) {
      for (int p = 0; p < found; ++p) out[p] = ToSample(plates_[p], raw.counts[p]);
      buffer_->Push(clock.Stamp(n++, arrival), out.data());
      ++samples_;
    };
    arrival = plates::Seconds(plates::Clock::now());
    decoder.Feed(reinterpret_cast<const uint8_t*>(rest.data()), rest.size(), on_sample);
    uint8_t buf[1024];
    while (!stop_) {
      try {
        const size_t got = io_->ReadSome(buf, sizeof buf, 0.2);
        arrival = plates::Seconds(plates::Clock::now());
        decoder.Feed(buf, got, on_sample);
        resyncs_ = decoder.resyncs();
      } catch (const std::exception&) {
        ++errors_;
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
      }
    }
  });
}

SerialPlates::~SerialPlates() { Stop(); }

void SerialPlates::Stop() {
  if (stop_.exchange(true)) return;
  if (thread_.joinable()) thread_.join();
  boost::system::error_code ec;
  if (io_->port.is_open()) {
    const uint8_t b = kStop;
    asio::write(io_->port, asio::buffer(&b, 1), ec);
    io_->port.close(ec);
  }
}

}  // namespace myolive::amti
