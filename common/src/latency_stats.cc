#include "sail/common/latency_stats.h"

#include <algorithm>
#include <cmath>

#include "sail/common/check.h"

namespace sail {

LatencyStats::LatencyStats(size_t window) : window_(window) {
  SAIL_THROW_UNLESS(window >= 1, "LatencyStats: the window needs at least one sample");
  ring_.reserve(window);
}

void LatencyStats::Add(double latency_s) {
  if (ring_.size() < window_) {
    ring_.push_back(latency_s);
  } else {
    ring_[next_] = latency_s;
  }
  next_ = (next_ + 1) % window_;
  ++samples_;
}

void LatencyStats::Clear() {
  ring_.clear();
  next_ = 0;
  samples_ = dropped_ = 0;
}

LatencySummary LatencyStats::Summary() const {
  LatencySummary s;
  s.samples = samples_;
  s.dropped = dropped_;
  if (ring_.empty()) return s;
  std::vector<double> v = ring_;
  std::sort(v.begin(), v.end());
  // Nearest-rank percentiles.
  const auto rank = [&](double q) {
    const size_t k = static_cast<size_t>(std::ceil(q * static_cast<double>(v.size())));
    return v[std::min(v.size() - 1, k == 0 ? 0 : k - 1)];
  };
  s.median_s = rank(0.5);
  s.p99_s = rank(0.99);
  s.max_s = v.back();
  return s;
}

}  // namespace sail
