// A pair of DDS domains of a test process's own (the returned one and the
// next, for tests with two servers), so tests running in parallel never
// hear each other. Claimed with a lock file per pair, held for the
// process's life: pids alone collide (test processes start in quick
// succession and spawn servers of their own).
#pragma once

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <string>

namespace sail::testing {

inline int ClaimTestDomain() {
  static const int domain = [] {
    constexpr int kFirst = 100, kPairs = 60;  // domains 100 .. 219
    for (int k = 0; k < kPairs; ++k) {
      const int d = kFirst + 2 * static_cast<int>((::getpid() + k) % kPairs);
      const std::string lock = "/tmp/sail-test-domain-" + std::to_string(d) + ".lock";
      const int fd = ::open(lock.c_str(), O_CREAT | O_RDWR | O_CLOEXEC, 0666);
      if (fd >= 0 && ::flock(fd, LOCK_EX | LOCK_NB) == 0) return d;  // fd stays open
      if (fd >= 0) ::close(fd);
    }
    return kFirst + 2 * static_cast<int>(::getpid() % kPairs);  // all taken: share one
  }();
  return domain;
}

}  // namespace sail::testing
