// The options of every command that joins a served world over DDS: the
// domain, the Cyclone configuration and the DDS Security keys, and the
// participant configuration they make.
#pragma once

#include <CLI/CLI.hpp>

#include <string>

#include "sail/protocol/dds.h"

namespace sail::cli {

struct DdsOptions {
  int domain = -1;           // -1: $SAIL_DDS_DOMAIN, else 0
  std::string config_file;   // empty: $SAIL_DDS_CONFIG, else the loopback configuration
  std::string security_dir;  // empty: an open domain
  bool shm = false;          // also $SAIL_DDS_SHM=1
};

// Adds --domain, --dds-config and --security to `cmd`. `role` names the
// key bundle this command needs from scripts/make-robot-keys.sh (server,
// commander or observer).
inline void AddDdsOptions(CLI::App* cmd, DdsOptions* o, const std::string& role) {
  cmd->add_option("--domain", o->domain, "DDS domain id (default: $SAIL_DDS_DOMAIN or 0)");
  cmd->add_option(
      "--dds-config", o->config_file,
      "Cyclone DDS XML (default: $SAIL_DDS_CONFIG or protocol/config/cyclonedds-loopback.xml)");
  cmd->add_option("--security", o->security_dir,
                  "DDS Security: the directory of this process's keys, a '" + role +
                      "' bundle of scripts/make-robot-keys.sh (docs/dds.md, Security); the "
                      "server and its clients must all use keys of one robot CA (default: an "
                      "open domain)");
  cmd->add_flag("--shm", o->shm,
                "exchange samples with processes on this host through iceoryx shared memory "
                "when a RouDi daemon runs (scripts/shm.sh start); without one, UDP, said once "
                "(docs/dds.md, Shared memory; default: $SAIL_DDS_SHM=1)");
}

inline protocol::DdsConfig MakeDdsConfig(const DdsOptions& o) {
  protocol::DdsConfig c;
  c.domain_id = o.domain >= 0 ? o.domain : protocol::DomainFromEnvironment(0);
  c.config_file = o.config_file;
  c.security_dir = o.security_dir;
  c.shared_memory = o.shm || protocol::SharedMemoryFromEnvironment();
  return c;
}

}  // namespace sail::cli
