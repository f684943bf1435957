// Shared benchmark settings: repetitions with median and p99 over them.
#pragma once

#include <benchmark/benchmark.h>

#include <algorithm>
#include <vector>

namespace myolive::bench {

inline double P99(const std::vector<double>& v) {
  std::vector<double> s = v;
  std::sort(s.begin(), s.end());
  return s[std::min(s.size() - 1, static_cast<size_t>(0.99 * s.size()))];
}

inline double Min(const std::vector<double>& v) { return *std::min_element(v.begin(), v.end()); }

// 30 repetitions of ≥ 20 ms each; report median and p99 of the per-repetition means, and their
// minimum (the least disturbed by other load: for comparing two builds on a noisy machine).
inline void Configure(benchmark::internal::Benchmark* b) {
  b->Repetitions(30)->MinTime(0.02)->ReportAggregatesOnly(true)->ComputeStatistics("p99", P99)
      ->ComputeStatistics("min", Min)->Unit(benchmark::kMicrosecond);
}

}  // namespace myolive::bench
