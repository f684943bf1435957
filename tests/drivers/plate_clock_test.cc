// Clock alignment: plate samples stamped from their counter and jittered arrivals, and the
// plates' wrench at a camera frame's time.
#include "drivers/plates/plate_clock.h"

#include <gtest/gtest.h>

#include <random>

namespace myolive::plates {
namespace {

TEST(SampleClock, PlacesSamplesWithinAQuarterMillisecondDespiteArrivalJitter) {
  for (double rate : {100.0, 1000.0}) {
    SampleClock clock(rate, 0.0002);
    std::mt19937 rng(7);
    std::exponential_distribution<double> jitter(1 / 0.002);  // mean 2 ms, tail beyond 10 ms
    const double t0 = 1234.5, drift = 50e-6;  // the plate's oscillator 50 ppm fast
    double worst = 0, worst_raw = 0;
    for (uint64_t n = 0; n < static_cast<uint64_t>(rate * 30); ++n) {
      const double truth = t0 + n / rate / (1 + drift);
      const double arrival = truth + 0.0002 + jitter(rng);
      const double stamp = clock.Stamp(n, arrival);
      if (n >= rate * 2) {  // after the first two seconds
        worst = std::max(worst, std::abs(stamp - truth));
        worst_raw = std::max(worst_raw, arrival - truth);
      }
    }
    std::printf("%.0f Hz: stamped within %.3f ms of truth (arrivals up to %.1f ms late)\n", rate,
                worst * 1e3, worst_raw * 1e3);
    EXPECT_LT(worst, 0.25e-3);
    EXPECT_GT(worst_raw, 10e-3);
  }
}

biomech::PlateSample Load(double fz) {
  biomech::PlateSample s;
  s.f_W = Eigen::Vector3d(0.1 * fz, 0, fz);
  s.n_WO = Eigen::Vector3d(0, -0.2 * fz, 0.01 * fz);
  return s;
}

TEST(PlateBuffer, InterpolatesToTheCameraTime) {
  PlateBuffer b(1, 64);
  biomech::PlateSample out;
  EXPECT_FALSE(b.At(0, &out));
  for (int n = 0; n < 200; ++n) {  // 1 kHz ramp: Fz = 1000 t, more samples than the ring holds
    const biomech::PlateSample s = Load(1000 * n * 1e-3);
    b.Push(n * 1e-3, &s);
  }
  ASSERT_TRUE(b.At(0.1905, &out));
  EXPECT_NEAR(out.f_W.z(), 190.5, 1e-9);
  EXPECT_NEAR(out.n_WO.y(), -0.2 * 190.5, 1e-9);
  ASSERT_TRUE(b.At(0.1, &out));  // before the oldest kept (n = 136; a ring of 64): held
  EXPECT_NEAR(out.f_W.z(), 136, 1e-9);
  ASSERT_TRUE(b.At(0.21, &out));  // just past the newest: held
  EXPECT_NEAR(out.f_W.z(), 199, 1e-9);
  EXPECT_FALSE(b.At(0.3, &out));  // stale
  EXPECT_EQ(out.f_W.z(), 0);
}

class FixedCameras : public pipeline::FrameSource {
 public:
  explicit FixedCameras(std::vector<double> arrivals) : arrivals_(std::move(arrivals)) {}
  std::string name() const override { return "fixed"; }
  double rate() const override { return 100; }
  bool Next(pipeline::SourceFrame* f) override {
    if (i_ == arrivals_.size()) return false;
    f->time = arrivals_[i_];
    f->arrival = Clock::time_point(std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(arrivals_[i_++])));
    return true;
  }
  void Stop() override {}

 private:
  std::vector<double> arrivals_;
  size_t i_ = 0;
};

TEST(CombinedSource, EachFrameGetsThePlatesAtItsExposureTime) {
  auto buffer = std::make_shared<PlateBuffer>(2);
  for (int n = 0; n < 1000; ++n) {  // two plates at 1 kHz, plate 2 carrying twice the load
    const biomech::PlateSample s[2] = {Load(n), Load(2 * n)};
    buffer->Push(10 + n * 1e-3, s);
  }
  // Frames arriving 5 ms after exposure; model plate 0 is the device's plate 1 and vice versa.
  CombinedSource src(std::make_unique<FixedCameras>(std::vector<double>{10.2052, 10.5}),
                     {{buffer, 1}, {buffer, 0}}, 0.005);
  pipeline::SourceFrame f;
  ASSERT_TRUE(src.Next(&f));
  ASSERT_EQ(f.plates.size(), 2u);
  EXPECT_NEAR(f.plates[0].f_W.z(), 2 * 200.2, 1e-6);
  EXPECT_NEAR(f.plates[1].f_W.z(), 200.2, 1e-6);
  ASSERT_TRUE(src.Next(&f));
  EXPECT_NEAR(f.plates[1].f_W.z(), 495, 1e-6);
  EXPECT_FALSE(src.Next(&f));
}

}  // namespace
}  // namespace myolive::plates
