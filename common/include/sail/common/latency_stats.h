// Measured latencies of a stream, for people to see what a robot actually
// experienced: the most recent samples (a bounded window) and their median,
// 99th percentile and maximum, plus how many samples were dropped.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace sail {

struct LatencySummary {
  uint64_t samples = 0;  // added since the start (not only the window)
  uint64_t dropped = 0;
  double median_s = 0.0, p99_s = 0.0, max_s = 0.0;  // over the window; 0 without samples
};

class LatencyStats {
 public:
  // Keeps the newest `window` samples (>= 1).
  explicit LatencyStats(size_t window = 2000);
  void Add(double latency_s);
  void AddDropped(uint64_t n = 1) { dropped_ += n; }
  void Clear();
  LatencySummary Summary() const;

 private:
  std::vector<double> ring_;
  size_t window_, next_ = 0;
  uint64_t samples_ = 0, dropped_ = 0;
};

}  // namespace sail
