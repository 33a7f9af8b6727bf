// `sail client`'s episode as a function, for the commands that drive a
// served robot along a reference (`sail client`, `sail sweep`).
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "cli/dds_options.h"
#include "sail/client/control_loop.h"
#include "sail/client/dds_robot.h"
#include "sail/protocol/messages.h"
#include "sail/server/served_world.h"

namespace sail::cli {

struct ClientOptions {
  std::string world = "franka_table";
  std::string robot;
  DdsOptions dds;
  std::string controller = "high";
  bool no_feed_forward = false;
  std::string track;
  double circle_radius_m = 0.0, circle_speed_m_s = 0.5, circle_laps = 1.0;
  std::vector<double> step_m;
  double speed_factor = 1.0;
  double duration_s = 0.0;
  server::ClockMode clock = server::ClockMode::kLockstep;
  bool no_reset = false;
  uint64_t seed = 0;
  std::string log_csv;
  double torque_rate_nm_s = 0.0;
  std::vector<std::string> cameras;  // frames to receive and measure
  std::string client_name;           // on ClientHealth (default host/pid)
  double connect_timeout_s = 10.0;   // for the server to appear
  // When set, waiting for the server stops once this answers false.
  std::function<bool()> server_alive;
};

struct ClientRun {
  client::TrackingStats stats;
  std::string world, robot;
  double duration_s = 0.0;
  std::vector<client::ControlLoop::Sample> log;
  // Measured latency: the client's view of its state stream, and the
  // server's (EpisodeStatus health of this robot) when it reported one.
  client::StateStreamStats stream;
  protocol::RobotHealthMsg server_health;
  bool have_server_health = false;
  // Per stream, as each side measured it (docs/dds.md): the client's state
  // stream and cameras, and the server's EpisodeStatus.streams.
  std::vector<protocol::StreamHealthMsg> client_streams, server_streams;
  // Per camera of ClientOptions::cameras: frames received, and whether they
  // came in place through shared memory (image_chunk; docs/dds.md).
  struct Camera {
    std::string name;
    uint64_t frames = 0;
    bool in_place = false;
  };
  std::vector<Camera> cameras;
};

// Connects to the served world, resets and starts an episode (unless
// no_reset), drives the robot along the reference and returns the tracking
// statistics. Throws sail::Error when no server answers or the options are bad.
ClientRun DriveClient(const ClientOptions& o);

}  // namespace sail::cli
