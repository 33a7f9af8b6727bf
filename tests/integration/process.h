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
// never hear each other. Each process owns two (TestDomain() and the next,
// for tests with two servers): test processes often get consecutive pids.
inline int TestDomain() { return 150 + 2 * static_cast<int>(::getpid() % 40); }

}  // namespace sail::testing
