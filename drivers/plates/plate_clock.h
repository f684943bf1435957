// Clock alignment of force plates with the cameras. A plate stream (serial, often 100 Hz–1 kHz)
// is stamped twice: by its own sample counter (exact spacing, unknown offset, the oscillator
// drifting slowly against ours) and by the host's steady clock on arrival (right offset plus a
// delay that is never negative: transmission and scheduling). SampleClock combines them — the
// sample's time is n / rate plus the smallest (arrival − n / rate) seen over the last two
// one-second blocks (the minimum-delay estimate, which follows drift block by block) minus the
// known transmission time of a sample. PlateBuffer keeps the recent samples of one device and
// gives the plates' wrench at any camera time by linear interpolation. CombinedSource puts
// camera frames and plate buffers together: each frame gets the plates at its exposure time
// (arrival − the camera's latency).
//
// Skew, measured in tests/drivers/plate_clock_test.cc: with arrival delays of 0.2 ms + an
// exponential jitter of mean 2 ms (tail beyond 10 ms), samples are placed within 0.25 ms of
// their true time; a camera frame's plate values are then those of within a quarter of a
// millisecond, plus the interpolation error of the plate's sampling (half a sample of a linear
// ramp is exact; curvature at 1 kHz is negligible for gait loads).
#pragma once

#include <array>
#include <chrono>
#include <memory>
#include <mutex>
#include <vector>

#include "server/biomech/force_plates.h"
#include "server/pipeline/frame_source.h"

namespace myolive::plates {

using Clock = std::chrono::steady_clock;

// Seconds on the steady clock (the frames' `arrival` in the same unit).
double Seconds(Clock::time_point t);

class SampleClock {
 public:
  // rate: samples per second; transmission: the time from a sample's instant to its arrival
  // at best (bytes on the wire), subtracted.
  SampleClock(double rate, double transmission = 0);
  // The time of sample n (counted from 0 without gaps) that arrived at `arrival` (s).
  double Stamp(uint64_t n, double arrival);
  double rate() const { return rate_; }

 private:
  double rate_, transmission_;
  double block_min_ = INFINITY, previous_min_ = INFINITY;
  uint64_t block_end_ = 0;
};

// One device's recent samples (up to kMaxPlates plates each), written by its reader thread and
// read by the pipeline's: fixed storage, short critical sections, no allocation after start.
class PlateBuffer {
 public:
  PlateBuffer(int plates, size_t capacity = 4096);
  int plates() const { return plates_; }
  void Push(double time, const biomech::PlateSample* samples);
  // The plates at time t, linearly interpolated between the samples around it; false (and
  // zero wrenches) when the buffer is empty or t is more than `stale` seconds past the newest.
  bool At(double t, biomech::PlateSample* out, double stale = 0.05) const;
  uint64_t pushed() const;

 private:
  struct Entry {
    double time = 0;
    std::array<biomech::PlateSample, biomech::kMaxPlates> s;
  };
  int plates_;
  std::vector<Entry> ring_;
  mutable std::mutex mu_;
  uint64_t count_ = 0;
};

// Which model plate comes from which device buffer and plate within it.
struct PlateRoute {
  std::shared_ptr<const PlateBuffer> buffer;
  int index = 0;
};

class CombinedSource : public pipeline::FrameSource {
 public:
  // routes[i] feeds model plate i. camera_latency: exposure → arrival of a camera frame, s.
  CombinedSource(std::unique_ptr<pipeline::FrameSource> cameras, std::vector<PlateRoute> routes,
                 double camera_latency = 0);
  std::string name() const override;
  double rate() const override { return cameras_->rate(); }
  bool Next(pipeline::SourceFrame* frame) override;
  void Stop() override { cameras_->Stop(); }
  pipeline::SourceStatus status() const override;

 private:
  std::unique_ptr<pipeline::FrameSource> cameras_;
  std::vector<PlateRoute> routes_;
  double camera_latency_;
  std::array<biomech::PlateSample, biomech::kMaxPlates> scratch_;
  std::atomic<uint64_t> stale_{0};
};

}  // namespace myolive::plates
