// Recording throughput: frames the size of the demo's (36 raw points and 2 plates; results with
// coordinates, efforts, 86 activations, feet and reactions) pushed as fast as the recorder
// takes them (at most 20 s of frames in flight): 60 s of a 100 Hz take per iteration, and a
// 1-hour trial once. Reports frames per second (÷ 100 = real-time factor) and bytes per frame.
#include <benchmark/benchmark.h>

#include <chrono>
#include <cstdio>
#include <thread>

#include "storage/recorder.h"

namespace {

using namespace myolive;

std::shared_ptr<const std::string> ResultMessage(uint64_t n) {
  v1::ServerMessage m;
  v1::Frame* f = m.mutable_frame();
  f->set_number(n), f->set_time(0.01 * n), f->set_state(v1::TRACKING);
  for (int i = 0; i < 52; ++i) f->add_coordinates(0.01f * i + n), f->add_efforts(i * 1.5f);
  for (int i = 0; i < 86; ++i) f->add_muscle_activations(0.01f * i);
  for (int i = 0; i < 36; ++i) f->add_point_labels(i);
  for (int s = 0; s < 2; ++s) {
    v1::FootReaction* fr = f->add_feet();
    for (int i = 0; i < 3; ++i) fr->add_force(300.5f), fr->add_cop(0.1f);
  }
  for (int j = 0; j < 6; ++j) {
    v1::JointReaction* r = f->add_joint_reactions();
    for (int i = 0; i < 3; ++i) r->add_force(1000.25f), r->add_moment(3.5f);
  }
  for (int i = 0; i < 54; ++i) f->add_body_positions(1.f);
  for (int i = 0; i < 864; ++i) f->add_muscle_points(0.5f);
  return std::make_shared<const std::string>(m.SerializeAsString());
}

void BM_Record(benchmark::State& state) {  // range(0): seconds of a 100 Hz take
  const std::string file = "/tmp/myolive_record_bench.db";
  std::remove(file.c_str());
  storage::Recorder rec(file);
  v1::RawFrame raw;
  uint64_t n = 0;
  for (auto _ : state) {
    rec.Start({"bench"});
    const uint64_t base = n;
    for (int64_t i = 0; i < 100 * state.range(0); ++i, ++n) {
      raw.Clear();
      raw.set_number(n), raw.set_time(0.01 * n);
      for (int p = 0; p < 108; ++p) raw.add_points(0.001f * p + 0.01f * i);
      for (int p = 0; p < 12; ++p) raw.add_plates(100.f + p);
      rec.Push(raw, ResultMessage(n));
      // Keep at most 20 s of frames in flight (the memory budget's business is bursts, not this).
      while (n + 1 - base - rec.stats().committed > 2000) std::this_thread::sleep_for(std::chrono::microseconds(200));
    }
    rec.Stop();
  }
  const auto st = rec.stats();
  state.counters["bytes_per_frame"] = static_cast<double>(st.bytes) / n;
  v1::ServerMessage stored;
  stored.ParseFromString(*ResultMessage(1));
  storage::CompactForStorage(stored.mutable_frame());
  state.counters["result_bytes_per_frame"] = static_cast<double>(stored.frame().ByteSizeLong());
  state.counters["dropped"] = static_cast<double>(st.dropped);
  state.SetItemsProcessed(static_cast<int64_t>(n));
}
BENCHMARK(BM_Record)->Arg(60)->Unit(benchmark::kMillisecond)->Iterations(5)->UseRealTime();
BENCHMARK(BM_Record)->Arg(3600)->Unit(benchmark::kMillisecond)->Iterations(1)->UseRealTime();  // the 1-hour trial

}  // namespace
