// Remote evaluation workers. `sail worker` runs ServeEvaluations on any host
// that has this project's worlds and checkpoints: it announces itself on an
// evaluation domain (twice a second) and runs the episodes a coordinator
// (`sail eval --remote`, RunEvaluation with EvalConfig::remote) hands it, one
// at a time, each on its own lockstep server/client pair, answering with the
// episode's record. Coordinator and workers find each other by DDS
// discovery; across hosts the channel needs a Cyclone configuration for the
// network (protocol/config/cyclonedds-network.xml, see docs/evaluation.md).
//
// Episodes are pure functions of world, seed, policy and settings, so a
// remote worker's record equals a local one's. A job names the digest of
// every checkpoint it needs; a worker whose checkpoint differs refuses it.
#pragma once

#include <cstdint>
#include <functional>
#include <string>

#include "sail/protocol/dds.h"

namespace sail::eval {

// The evaluation channel's default DDS domain: the highest a secured
// channel can use, above the domains that servers, sweeps and tests pick.
constexpr int kDefaultEvalDomain = protocol::kMaxSecuredDomainId;

struct WorkerConfig {
  std::string name;  // unique on the domain; empty: <host>/<pid>
  int eval_domain = kDefaultEvalDomain;
  // Cyclone XML of the evaluation channel; empty: $SAIL_DDS_CONFIG, else the
  // shipped loopback configuration. The worker's own server/client pair
  // always uses $SAIL_DDS_CONFIG or loopback.
  std::string dds_config;
  // DDS Security keys of the evaluation channel (a bundle from
  // scripts/make-eval-keys.sh): only coordinators with keys from the same
  // CA see this worker; empty: an open channel. Needs eval_domain <=
  // protocol::kMaxSecuredDomainId.
  std::string security_dir;
  std::string policies_dir = "policy/checkpoints";
  std::string server_executable;   // empty: this executable
  std::string log_dir = ".";       // its servers' logs
  int first_domain = -1;           // its server/client pair's domain; < 0: from the pid
  std::string robot_security_dir;  // its pair's robot command path keys (EvalConfig's)
  double connect_timeout_s = 60.0;
  // Its server's poll for commands (EvalConfig::server_spin_wait_us; < 0:
  // by its own pair against this host's CPUs, other workers on the host
  // not counted).
  int server_spin_wait_us = -1;
  int max_jobs = 0;  // stop after this many episodes (0: serve until stopped)
};

// What ServeEvaluations tells its caller: a line per job taken and done.
using WorkerLog = std::function<void(const std::string& line)>;

// Serves until `stop()` returns true (polled every 0.2 s) or max_jobs
// episodes ran; returns the number of episodes run (failed ones included:
// their error goes back to the coordinator, the worker stays). Throws
// sail::Error when the DDS channel cannot be set up.
int ServeEvaluations(const WorkerConfig& config, const std::function<bool()>& stop,
                     const WorkerLog& log = {});

// FNV-1a (64 bit, hex) over the names and bytes of the regular files of a
// checkpoint directory, in name order. Throws sail::Error when it cannot be read.
std::string CheckpointDigest(const std::string& dir);

// "<host>/<pid>", the default name of a worker or coordinator.
std::string DefaultPeerName();

}  // namespace sail::eval
