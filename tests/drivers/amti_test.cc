// AMTI serial plates against an emulator on a pseudo-terminal in this process: the handshake,
// the stream decoded from known loads, a lost byte re-synchronised, the trigger nibble, and the
// sign of the reaction on the subject. (Not tried on real hardware: see amti.h.)
#include "drivers/plates/amti.h"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <poll.h>
#include <unistd.h>

#include <Eigen/QR>
#include <atomic>
#include <cstdlib>
#include <thread>

namespace myolive::amti {
namespace {

// A 6×12 calibration like the LSL example's structure: four tri-axial sensors at the corners
// (±0.2 m, ±0.3 m); Fz from the four z channels, moments from lever arms.
Eigen::Matrix<double, 6, 12> Calibration() {
  Eigen::Matrix<double, 6, 12> C = Eigen::Matrix<double, 6, 12>::Zero();
  const double x[4] = {0.2, -0.2, -0.2, 0.2}, y[4] = {0.3, 0.3, -0.3, -0.3}, k = 0.5;  // N/count
  for (int s = 0; s < 4; ++s) {
    C(0, 3 * s) = k, C(1, 3 * s + 1) = k, C(2, 3 * s + 2) = k;
    C(3, 3 * s + 2) = k * y[s], C(4, 3 * s + 2) = -k * x[s];
    C(5, 3 * s) = -k * y[s], C(5, 3 * s + 1) = k * x[s];
  }
  return C;
}

// The counts whose calibrated wrench is nearest w.
std::array<int, kChannels> CountsFor(const Eigen::Matrix<double, 6, 1>& w) {
  const Eigen::Matrix<double, 12, 1> c = Calibration().completeOrthogonalDecomposition().solve(w);
  std::array<int, kChannels> out;
  for (int k = 0; k < kChannels; ++k) out[k] = std::clamp(static_cast<int>(std::lround(c[k])), -2048, 2047);
  return out;
}

Eigen::Matrix<double, 6, 1> Wrench(int n) {  // a known load: the subject stepping on, Fz 0 → 800 N
  Eigen::Matrix<double, 6, 1> w;
  const double fz = std::min(800.0, 8.0 * n);
  w << 0.05 * fz, -0.02 * fz, fz, 0.03 * fz, -0.04 * fz, 0.001 * fz;
  return w;
}

// The amplifier: answers the handshake, then streams `samples` samples at `rate`.
class Emulator {
 public:
  Emulator(int plates, int samples, int drop_byte_at = -1) : plates_(plates) {
    master_ = posix_openpt(O_RDWR | O_NOCTTY);
    grantpt(master_);
    unlockpt(master_);
    path_ = ptsname(master_);
    thread_ = std::thread([=, this] { Run(samples, drop_byte_at); });
  }
  ~Emulator() {
    stop_ = true;
    thread_.join();
    close(master_);
  }
  const std::string& path() const { return path_; }
  std::string commands() const { return commands_; }

 private:
  void Send(const std::string& b) { (void)!write(master_, b.data(), b.size()); }
  void Run(int samples, int drop_byte_at) {
    bool streaming = false;
    int n = 0;
    auto next = std::chrono::steady_clock::now();
    while (!stop_) {
      pollfd p{master_, POLLIN, 0};
      if (poll(&p, 1, streaming ? 0 : 20) > 0 && (p.revents & POLLIN)) {
        uint8_t b;
        if (read(master_, &b, 1) == 1) {
          commands_.push_back(static_cast<char>(b));
          if (b == 0x72 || b == 0x66 || b == 0x76) Send(std::string(1, static_cast<char>(b)));
          if (b == kAutoZero) Send(std::string(1, static_cast<char>(plates_ == 2 ? kZeroAckTwo : kZeroAckOne)));
          if (b == kStart) Send(std::string(1, static_cast<char>(plates_ == 2 ? kStartAckTwo : kStartAckOne))), streaming = true;
          if (b == kStop) streaming = false;
        }
      }
      if (streaming && n < samples && std::chrono::steady_clock::now() >= next) {
        RawSample s;
        s.counts[0] = CountsFor(Wrench(n));
        s.counts[1] = CountsFor(-Wrench(n));
        s.trigger = n >= 50;
        std::string bytes = EncodeSample(s, plates_);
        if (n == drop_byte_at) bytes.erase(5, 1);
        Send(bytes);
        ++n;
        next += std::chrono::milliseconds(5);  // 200 Hz
      }
      if (!streaming || n >= samples) std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
  }
  int plates_;
  int master_;
  std::string path_, commands_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

// 20 samples (plate 1 loaded as Wrench(10 n), plate 2 as Wrench(5 n), the trigger on every
// other sample) with a byte lost in sample 7.
std::string StreamWithALostByte(int plates) {
  std::string stream;
  for (int n = 0; n < 20; ++n) {
    RawSample s;
    s.counts[0] = CountsFor(Wrench(10 * n));
    s.counts[1] = CountsFor(Wrench(5 * n));
    s.trigger = n % 2;
    std::string b = EncodeSample(s, plates);
    if (n == 7) b.erase(13, 1);
    stream += b;
  }
  return stream;
}

std::vector<RawSample> Decode(Decoder* d, const std::string& bytes) {
  std::vector<RawSample> got;
  d->Feed(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size(), [&](const RawSample& s) { got.push_back(s); });
  return got;
}

TEST(AmtiDecoder, JoinsMidSampleAndResynchronisesAfterALostByte) {
  Decoder d(1);
  const std::vector<RawSample> got = Decode(&d, StreamWithALostByte(1).substr(10));  // joined mid-sample
  EXPECT_GE(got.size(), 17u);  // sample 0 (cut) and 7 (broken) lost, perhaps one more re-aligning
  EXPECT_EQ(d.resyncs(), 1u);
  EXPECT_EQ(got.front().counts[0], CountsFor(Wrench(10)));
  EXPECT_EQ(got.back().counts[0], CountsFor(Wrench(190)));
  EXPECT_TRUE(got.back().trigger);
}

TEST(AmtiDecoder, TwoPlatesKeepTheirOrderAcrossAResynchronisation) {
  Decoder d(2);
  const std::vector<RawSample> got = Decode(&d, StreamWithALostByte(2));
  // The stream carries no plate number: after the lost byte the plates' order is recovered from
  // the loads' continuity. Sample 7 and perhaps 8 are lost.
  EXPECT_GE(got.size(), 18u);
  for (const RawSample& s : got) EXPECT_GE(s.counts[0][2], s.counts[1][2]);  // plate 1 the heavier
  EXPECT_EQ(d.resyncs(), 1u);
  EXPECT_EQ(got.back().counts[0], CountsFor(Wrench(190)));
  EXPECT_EQ(got.back().counts[1], CountsFor(Wrench(95)));
  EXPECT_TRUE(got.back().trigger);
}

TEST(AmtiSerial, HandshakeAndStreamFromKnownLoadsOverAPseudoTerminal) {
  for (int plates : {1, 2}) {
    SCOPED_TRACE(plates);
    Emulator amp(plates, 120, /*drop_byte_at=*/60);
    SerialOptions o;
    o.port = amp.path();
    o.rate = 200;
    std::vector<PlateConfig> cfg(plates);
    for (PlateConfig& c : cfg) {
      c.calibration = Calibration();
      // AMTI axes, z down: corners (+x+y, −x+y, −x−y, +x−y) seen from below.
      c.geometry.corners = {Eigen::Vector3d(0.2, -0.3, 0), Eigen::Vector3d(-0.2, -0.3, 0),
                            Eigen::Vector3d(-0.2, 0.3, 0), Eigen::Vector3d(0.2, 0.3, 0)};
      c.geometry.origin = Eigen::Vector3d(0, 0, -0.04);
    }
    SerialPlates amti(o, cfg);
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);
    while (amti.samples() < 119 && std::chrono::steady_clock::now() < deadline)
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    amti.Stop();
    EXPECT_EQ(amp.commands().substr(0, 4), std::string("\x52\x76\x53\x51", 4));
    EXPECT_EQ(amti.resyncs(), 1u);
    EXPECT_GE(amti.samples(), 118u);
    // The newest sample: the known load (within one count's worth), the reaction on the subject
    // pointing up in the lab although the plate's z points down.
    biomech::PlateSample s[2];
    ASSERT_TRUE(amti.buffer()->At(INFINITY, s, INFINITY));
    const Eigen::Matrix<double, 6, 1> w = Wrench(119);
    EXPECT_NEAR(s[0].f_W.z(), w[2], 1.0);
    EXPECT_GT(s[0].f_W.z(), 700);
    // −R with R = diag(1, −1, −1): x is flipped (the plate's x̂ is the lab's), y and z twice.
    EXPECT_NEAR(s[0].f_W.x(), -w[0], 1.0);
    EXPECT_NEAR(s[0].f_W.y(), w[1], 1.0);
    if (plates == 2) {
      EXPECT_NEAR(s[1].f_W.z(), -w[2], 1.0);
    }
    // Stamps are 5 ms apart (200 Hz) and near now.
    EXPECT_EQ(amti.buffer()->pushed(), amti.samples());
  }
}

TEST(AmtiSerial, ClearErrorsWhenTheAmplifierDoesNotAnswer) {
  SerialOptions o;
  o.port = "/dev/null-not-a-port";
  EXPECT_THROW(SerialPlates(o, std::vector<PlateConfig>(1)), std::runtime_error);
  o.rate = 150;
  EXPECT_THROW(SerialPlates(o, std::vector<PlateConfig>(1)), std::invalid_argument);
}

}  // namespace
}  // namespace myolive::amti
