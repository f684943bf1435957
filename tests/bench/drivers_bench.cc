// Driver throughput: one NatNet 3.0 / 4.1 frame with 40 labeled markers parsed (target ≤ 5 µs),
// and a 10-minute C3D (100 Hz, 40 markers, two 6-channel plates at 1 kHz; float storage) read
// from memory and turned into lab terms (target ≥ 100× real time).
#include <benchmark/benchmark.h>

#include <random>

#include "drivers/natnet/natnet.h"
#include "drivers/replay/c3d_trial.h"
#include "formats/c3d.h"

namespace {

using namespace myolive;

std::string Frame40(natnet::Version v) {
  natnet::FrameOfData f;
  f.frame_number = 1;
  f.marker_sets.push_back({"all", {}});
  for (int i = 0; i < 40; ++i) {
    natnet::LabeledMarker m;
    m.id = 1 << 16 | (i + 1);
    m.position = Eigen::Vector3f(0.01f * i, 1.0f, -0.5f);
    m.size = 0.014f;
    m.params = 0x0e;
    f.marker_sets[0].markers.push_back(m.position);
    f.labeled_markers.push_back(m);
  }
  return natnet::EncodeFrame(f, v);
}

void BM_NatNetParse40Markers(benchmark::State& state) {
  const natnet::Version v{static_cast<int>(state.range(0)), static_cast<int>(state.range(1))};
  const std::string d = Frame40(v);
  natnet::FrameOfData f;
  natnet::ParseFrame(d, v, &f);  // storage grown once
  for (auto _ : state) {
    natnet::ParseFrame(d, v, &f);
    benchmark::DoNotOptimize(f.labeled_markers.data());
  }
  state.counters["bytes"] = static_cast<double>(d.size());
}
BENCHMARK(BM_NatNetParse40Markers)->Args({3, 0})->Args({4, 1})->Repetitions(5)->ReportAggregatesOnly();

std::string TenMinuteC3d() {
  files::C3dFile f;
  f.point_rate = 100;
  f.analog_per_frame = 10;
  const int frames = 60000, points = 40, channels = 12;
  for (int i = 0; i < points; ++i) f.point_labels.push_back("M" + std::to_string(i));
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(-1000, 1000);
  f.points.resize(frames, 3 * points);
  for (long i = 0; i < f.points.size(); ++i) f.points.data()[i] = u(rng);
  f.residuals = Eigen::MatrixXd::Constant(frames, points, 0.5);
  f.analog_units.assign(channels, "N");
  for (int c = 0; c < channels; ++c) f.analog_labels.push_back("A" + std::to_string(c));
  f.analog.resize(frames * 10, channels);
  for (long i = 0; i < f.analog.size(); ++i) f.analog.data()[i] = u(rng);
  for (int p = 0; p < 2; ++p) {
    files::C3dForcePlate plate;
    plate.type = 2;
    for (int c = 0; c < 6; ++c) plate.channels.push_back(6 * p + c);
    plate.corners = {Eigen::Vector3d(600, 400 + 400 * p, 0), Eigen::Vector3d(0, 400 + 400 * p, 0),
                     Eigen::Vector3d(0, 400 * p, 0), Eigen::Vector3d(600, 400 * p, 0)};
    plate.origin = {0, 0, -40};
    f.plates.push_back(plate);
  }
  return files::WriteC3d(f);
}

void BM_ReadTenMinuteC3d(benchmark::State& state) {
  const std::string bytes = TenMinuteC3d();
  for (auto _ : state) {
    const replay::C3dTrial t = replay::ToTrial(files::ReadC3d(bytes, "bench.c3d"));
    benchmark::DoNotOptimize(t.samples.data());
  }
  state.counters["MB"] = bytes.size() / 1e6;
  state.counters["x_real_time"] = benchmark::Counter(600.0 * state.iterations(), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_ReadTenMinuteC3d)->Unit(benchmark::kMillisecond)->Iterations(3);

}  // namespace
