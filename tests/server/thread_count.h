// The threads this test process has now (its tasks in /proc), for tests
// that no thread of a driver outlives what started it.
#pragma once

#include <filesystem>

namespace sail::server {

inline int ThreadCount() {
  int n = 0;
  for ([[maybe_unused]] const auto& task : std::filesystem::directory_iterator("/proc/self/task"))
    ++n;
  return n;
}

}  // namespace sail::server
