// Child processes for integration tests: the server (and helper clients) run
// as real processes, talking to the test over DDS.
#pragma once

#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <thread>

#include "sail/common/child_process.h"

namespace sail::testing {

using sail::ChildProcess;

// A DDS domain of this test process's own, so tests running in parallel
// never hear each other.
inline int TestDomain() { return 150 + static_cast<int>(::getpid() % 80); }

}  // namespace sail::testing
