// AMTI force plates on a serial amplifier (AccuGait/AccuSway with the serial interface), from
// the public description of their behaviour (PROTOCOLS.md §AMTI over serial — the Lab
// Streaming Layer app's; NOT TRIED ON REAL HARDWARE). 8N1 at 57600 baud for 50 Hz, 115200 for
// 100 and 200 Hz. Host → amplifier single bytes: 0x52 stop, a rate byte (0x72 50 Hz, 0x66 100 Hz,
// 0x76 200 Hz; echoed), 0x53 auto-zero (answered 0x54 for one plate, 0x64 for two; can take
// ~10 s), 0x51 start (answered 0x55 / 0x56). Then per sample, per plate, 12 little-endian 16-bit
// words: the low 12 bits an offset-binary ADC value (− 2048), the high nibble the channel index
// 0…11 — channel 0's nibble is 0xF while the trigger input is active. A lost byte is found by
// those nibbles and the stream re-synchronised (counted). Wrench = C (6×12, the plate's
// calibration sheet) · counts: Fx Fy Fz Mx My Mz, the load the subject applies to the plate in
// its axes, about the transducer origin (N, N·m) — AMTI's convention; the reaction on the
// subject is its negative. With two plates the stream carries no plate number: it starts with
// plate 1 after the start acknowledgement, and after a resynchronisation the first complete
// group of 12 words is given to the plate whose previous counts it is nearer (loads change
// little in 5–20 ms): unverified on hardware.
#pragma once

#include <Eigen/Core>
#include <array>
#include <atomic>
#include <functional>
#include <memory>
#include <string>
#include <thread>

#include "drivers/plates/plate_clock.h"
#include "server/biomech/model.h"

namespace myolive::amti {

constexpr uint8_t kStart = 0x51, kStop = 0x52, kAutoZero = 0x53;
constexpr uint8_t kZeroAckOne = 0x54, kZeroAckTwo = 0x64, kStartAckOne = 0x55, kStartAckTwo = 0x56;
constexpr int kChannels = 12;

// The rate byte and baud rate for 50, 100 or 200 Hz; std::invalid_argument otherwise.
uint8_t RateCommand(int hz);
int BaudRate(int hz);

struct RawSample {
  std::array<std::array<int, kChannels>, 2> counts{};  // value − 2048, per plate
  bool trigger = false;
};

// Bytes → samples for `plates` (1 or 2) plates. Allocation-free.
class Decoder {
 public:
  explicit Decoder(int plates);
  // Calls on_sample(const RawSample&) for each complete sample in the bytes fed so far.
  void Feed(const uint8_t* bytes, size_t n, const std::function<void(const RawSample&)>& on_sample);
  uint64_t resyncs() const { return resyncs_; }
  uint64_t samples() const { return samples_; }

 private:
  int plates_;
  bool have_low_ = false;
  uint8_t low_ = 0;
  int word_ = 0;  // index of the next word in the sample, 0 … 12·plates − 1
  bool synced_ = false, phase_unknown_ = false;
  RawSample cur_, last_;
  uint64_t resyncs_ = 0, samples_ = 0;
};

// 16-bit words of one sample, for emulators and tests: counts in [−2048, 2047].
std::string EncodeSample(const RawSample& s, int plates);

// One plate of the amplifier: its calibration and where it lies in the lab.
struct PlateConfig {
  Eigen::Matrix<double, 6, 12> calibration = Eigen::Matrix<double, 6, 12>::Zero();
  biomech::ForcePlate geometry;  // corners in the plate's own order (its x̂, ŷ), origin: transducer
};

// The reaction on the subject in lab axes (PlateSample) from one plate's counts.
biomech::PlateSample ToSample(const PlateConfig& plate, const std::array<int, kChannels>& counts);

struct SerialOptions {
  std::string port;  // e.g. /dev/ttyUSB0
  int rate = 100;    // Hz: 50, 100 or 200
  double zero_timeout = 15;  // s, for the auto-zero acknowledgement
};

// Opens the port, runs stop → rate → auto-zero → start, and streams on its own thread into a
// PlateBuffer (one entry per sample, stamped by a SampleClock). Throws std::runtime_error with
// the step that failed. plates.size() must match the amplifier's answer (1 or 2).
class SerialPlates {
 public:
  SerialPlates(SerialOptions options, std::vector<PlateConfig> plates);
  ~SerialPlates();
  std::shared_ptr<const plates::PlateBuffer> buffer() const { return buffer_; }
  int plates() const { return static_cast<int>(plates_.size()); }
  uint64_t samples() const { return samples_; }
  uint64_t resyncs() const { return resyncs_; }
  uint64_t errors() const { return errors_; }
  void Stop();

 private:
  struct Io;
  SerialOptions options_;
  std::vector<PlateConfig> plates_;
  std::unique_ptr<Io> io_;
  std::shared_ptr<plates::PlateBuffer> buffer_;
  std::atomic<uint64_t> samples_{0}, resyncs_{0}, errors_{0};
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

}  // namespace myolive::amti
