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

// 30 repetitions of ≥ 20 ms each; report median and p99 of the per-repetition means.
inline void Configure(benchmark::internal::Benchmark* b) {
  b->Repetitions(30)->MinTime(0.02)->ReportAggregatesOnly(true)->ComputeStatistics("p99", P99)
      ->Unit(benchmark::kMicrosecond);
}

}  // namespace myolive::bench
