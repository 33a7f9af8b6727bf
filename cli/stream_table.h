// Measured latency per stream as a table for people: what `sail client`,
// `sail rollout` and `sail monitor` print from EpisodeStatus.streams (the
// server's view) and ClientHealth.streams (a client's view).
#pragma once

#include <cstdio>
#include <string>
#include <vector>

#include "sail/protocol/messages.h"

namespace sail::cli {

inline void PrintStreamHeader(std::FILE* out) {
  std::fprintf(out, "%-28s %-12s %10s %10s %10s %9s %8s\n", "stream", "side", "median_ms", "p99_ms",
               "max_ms", "samples", "dropped");
}

// One line per stream, `side` naming who measured it.
inline void PrintStreams(std::FILE* out, const std::string& side,
                         const std::vector<protocol::StreamHealthMsg>& streams) {
  for (const auto& s : streams)
    std::fprintf(out, "%-28s %-12s %10.3f %10.3f %10.3f %9llu %8llu\n", s.stream.c_str(),
                 side.c_str(), 1e3 * s.latency_median_s, 1e3 * s.latency_p99_s,
                 1e3 * s.latency_max_s, static_cast<unsigned long long>(s.samples),
                 static_cast<unsigned long long>(s.dropped));
}

}  // namespace sail::cli
