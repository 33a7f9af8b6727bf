// Child processes for integration tests: the server (and helper clients) run
// as real processes, talking to the test over DDS.
#pragma once

#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <string>
#include <thread>

#include "../test_domain.h"
#include "sail/common/child_process.h"

namespace sail::testing {

using sail::ChildProcess;

// This test process's own pair of DDS domains (tests/test_domain.h).
inline int TestDomain() { return ClaimTestDomain(); }

}  // namespace sail::testing
