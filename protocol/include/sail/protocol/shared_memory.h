// The same-host shared-memory path of DDS: Cyclone's iceoryx transport,
// which needs the iceoryx RouDi daemon (`iox-roudi`, Debian's `iceoryx`
// package) running on the host. A participant made with
// DdsConfig::shared_memory exchanges samples with the participants of other
// processes on this host through shared memory instead of loopback UDP;
// discovery, peers on other hosts and the topics iceoryx cannot carry stay
// on UDP (docs/dds.md, "Shared memory").
#pragma once

#include <cstddef>
#include <memory>
#include <string>

#include "sail/common/child_process.h"

namespace sail::protocol {

// Whether a RouDi serves this host: its socket (/tmp/roudi) accepts a
// connection. Nothing is registered with it.
bool RouDiRunning();

// A RouDi for the lifetime of this object: started (iox-roudi with
// protocol/config/iceoryx-roudi.toml, output in `log_path`) unless one
// already runs, in which case that one is used and left alone. The one it
// started is stopped by its PID (SIGTERM) when this object goes.
//
// Precondition: the process holding it has no shared-memory participant of
// its own, and outlives the processes that use it. A stopping RouDi sends
// SIGTERM to every process still registered with it (iceoryx 2.0), and a
// process stays registered from its first shared-memory participant until
// it exits. So servers and clients (and `sail eval`, whose clients run in
// its own process) only use a RouDi that runs: scripts/shm.sh starts one
// for a host; the shared-memory test holds one over its peer processes.
class RouDiDaemon {
 public:
  // Throws sail::Error when iox-roudi is not installed or does not come up
  // within 10 s (its log is in the message).
  explicit RouDiDaemon(const std::string& log_path);
  ~RouDiDaemon();
  RouDiDaemon(const RouDiDaemon&) = delete;
  RouDiDaemon& operator=(const RouDiDaemon&) = delete;

  // True when this object started the daemon (and stops it); false when it
  // found one running.
  bool started() const { return process_ != nullptr; }
  // The daemon's PID when started() (else 0).
  int pid() const;

 private:
  std::unique_ptr<ChildProcess> process_;
};

// The largest sample protocol/config/iceoryx-roudi.toml has a chunk for
// (its largest pool, 4 MiB, less a margin for iceoryx's and Cyclone's
// headers). A larger one cannot be published on shared memory.
constexpr size_t kMaxSharedMemorySampleBytes = (4u << 20) - 4096;

}  // namespace sail::protocol
