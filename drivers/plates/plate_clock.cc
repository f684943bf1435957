#include "drivers/plates/plate_clock.h"

#include <algorithm>
#include <cassert>
#include <cmath>

namespace myolive::plates {

double Seconds(Clock::time_point t) {
  return std::chrono::duration<double>(t.time_since_epoch()).count();
}

SampleClock::SampleClock(double rate, double transmission) : rate_(rate), transmission_(transmission) {
  assert(rate > 0);
}

double SampleClock::Stamp(uint64_t n, double arrival) {
  const double nominal = n / rate_;
  const uint64_t block = static_cast<uint64_t>(std::ceil(rate_));  // one second of samples
  if (n >= block_end_) {
    previous_min_ = block_min_;
    block_min_ = INFINITY;
    block_end_ = (n / block + 1) * block;
  }
  block_min_ = std::min(block_min_, arrival - nominal);
  return nominal + std::min(block_min_, previous_min_) - transmission_;
}

PlateBuffer::PlateBuffer(int plates, size_t capacity) : plates_(plates), ring_(capacity) {
  assert(plates > 0 && plates <= biomech::kMaxPlates && capacity >= 2);
}

void PlateBuffer::Push(double time, const biomech::PlateSample* samples) {
  std::lock_guard<std::mutex> lock(mu_);
  Entry& e = ring_[count_ % ring_.size()];
  e.time = time;
  std::copy(samples, samples + plates_, e.s.begin());
  ++count_;
}

uint64_t PlateBuffer::pushed() const {
  std::lock_guard<std::mutex> lock(mu_);
  return count_;
}

bool PlateBuffer::At(double t, biomech::PlateSample* out, double stale) const {
  std::lock_guard<std::mutex> lock(mu_);
  const size_t n = std::min<uint64_t>(count_, ring_.size());
  auto entry = [&](size_t k) -> const Entry& {  // k = 0: the oldest kept
    return ring_[(count_ - n + k) % ring_.size()];
  };
  if (n == 0 || t > entry(n - 1).time + stale) {
    std::fill(out, out + plates_, biomech::PlateSample());
    return false;
  }
  if (t >= entry(n - 1).time) {
    std::copy(entry(n - 1).s.begin(), entry(n - 1).s.begin() + plates_, out);
    return true;
  }
  if (t <= entry(0).time) {
    std::copy(entry(0).s.begin(), entry(0).s.begin() + plates_, out);
    return true;
  }
  // The first entry after t, by bisection over the ring in time order.
  size_t lo = 0, hi = n - 1;
  while (hi - lo > 1) {
    const size_t mid = (lo + hi) / 2;
    (entry(mid).time <= t ? lo : hi) = mid;
  }
  const Entry &a = entry(lo), &b = entry(hi);
  const double w = b.time > a.time ? (t - a.time) / (b.time - a.time) : 0;
  for (int p = 0; p < plates_; ++p) {
    out[p].f_W = (1 - w) * a.s[p].f_W + w * b.s[p].f_W;
    out[p].n_WO = (1 - w) * a.s[p].n_WO + w * b.s[p].n_WO;
  }
  return true;
}

CombinedSource::CombinedSource(std::unique_ptr<pipeline::FrameSource> cameras,
                               std::vector<PlateRoute> routes, double camera_latency)
    : cameras_(std::move(cameras)), routes_(std::move(routes)), camera_latency_(camera_latency) {}

std::string CombinedSource::name() const {
  return cameras_->name() + " + " + std::to_string(routes_.size()) + " force plates";
}

bool CombinedSource::Next(pipeline::SourceFrame* f) {
  if (!cameras_->Next(f)) return false;
  const double t = Seconds(f->arrival) - camera_latency_;
  f->plates.resize(routes_.size());
  bool fresh = true;
  for (size_t i = 0; i < routes_.size(); ++i) {
    fresh &= routes_[i].buffer->At(t, scratch_.data());
    f->plates[i] = scratch_[routes_[i].index];
  }
  if (!fresh) ++stale_;
  return true;
}

pipeline::SourceStatus CombinedSource::status() const {
  pipeline::SourceStatus s = cameras_->status();
  if (stale_ > 0 && s.last_error.empty())
    s.last_error = std::to_string(stale_.load()) + " frames without current force-plate data";
  return s;
}

}  // namespace myolive::plates
