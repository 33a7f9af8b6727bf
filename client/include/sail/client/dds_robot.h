// One arm over the DDS topic contract, as DdsEpisode drives it: read() the
// newest state, write() a command (ros2_control's hardware-interface split),
// with the stream statistics the client reports; and the conversions between
// the contract's messages and the controller's types.
#pragma once

#include <chrono>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "sail/client/control_target.h"
#include "sail/common/latency_stats.h"
#include "sail/protocol/dds.h"
#include "sail/protocol/messages.h"

namespace sail::client {

// The world-frame tool pose a state reports.
Eigen::Isometry3d ToolPose(const protocol::RobotStateMsg& state);
// A message's joint values (q_rad, qd_rad_s, tau_nm) as a vector.
Eigen::VectorXd ToVector(const std::vector<double>& values);
// An arm's command as the answer to the state of `tick` measured at `stamp_s`.
protocol::JointCommandMsg ToJointCommand(const ArmCommand& command, int64_t tick, double stamp_s);

// What the client saw of its robot's state stream: how regularly states
// arrived (wall clock), how many ticks it never saw, and how many new ticks
// repeated an old measurement (a sample dropped or still delayed upstream).
struct StateStreamStats {
  LatencySummary inter_arrival;  // wall time between consecutive new states
  // Sim-time age of each new state on arrival (the tick it asks for minus
  // its measurement stamp: the observation delay the client experiences);
  // only with set_tick_period_s.
  LatencySummary age;
  uint64_t states = 0;
  uint64_t ticks_missed = 0;  // gaps in the tick sequence beyond the control period
  uint64_t stale = 0;         // a new tick carrying the previous measurement's stamp
};

class DdsRobot {
 public:
  DdsRobot(const protocol::Participant& participant, const std::string& world,
           const std::string& robot);
  // Waits until the robot is reachable (a state arrived and our commands'
  // reader was discovered); false on timeout.
  bool Connect(double timeout_s);
  // Connect, giving up early once `alive` answers false (a server process
  // the caller started has exited), so a slow start can have a long timeout.
  bool Connect(double timeout_s, const std::function<bool()>& alive);
  // The newest state, waiting up to timeout_s for one newer than the last
  // read (tick increased); false on timeout (`state` then holds the last one).
  bool read(protocol::RobotStateMsg* state, double timeout_s);
  // Sends a command; the sequence number is filled in.
  void write(protocol::JointCommandMsg command);
  // Sends the last command again (a lockstep server re-publishes a state
  // whose answer it did not get).
  void RepeatLast();
  // From now on, states of episodes before `episode` are stale and skipped
  // (pass EpisodeStatusMsg::episode after a reset).
  void SetEpisode(uint32_t episode);
  // The newest state without marking it read (read() still returns it);
  // waits up to timeout_s for a first one.
  bool Peek(protocol::RobotStateMsg* state, double timeout_s);
  const std::string& robot() const { return robot_; }
  // Discovery, for diagnosis: readers of our commands found so far, and
  // whether any state arrived.
  int command_readers() const { return command_pub_.matched(); }
  bool heard() const { return have_state_; }
  // The physics step, so a state's tick gives the sim time it was sent at.
  void set_tick_period_s(double dt_s) { tick_period_s_ = dt_s; }
  StateStreamStats stream_stats() const;  // thread-safe
  // The newest tick seen this episode (-1 before any); thread-safe.
  int64_t newest_tick() const;
  // The same as topic entries: "<robot>/state" (age; dropped = ticks never
  // seen + stale repeats) and "<robot>/state_interarrival" (wall clock).
  std::vector<protocol::StreamHealthMsg> stream_health() const;

 private:
  std::string robot_;
  protocol::Subscriber<protocol::RobotStateMsg> state_sub_;
  protocol::Publisher<protocol::JointCommandMsg> command_pub_;
  std::vector<protocol::RobotStateMsg> inbox_;
  protocol::RobotStateMsg latest_;
  bool have_state_ = false;
  int64_t last_read_tick_ = -1;
  uint32_t min_episode_ = 0;
  uint64_t seq_ = 0;
  protocol::JointCommandMsg last_command_;
  // Stream statistics of the current episode (guarded: another thread may
  // report them while the control loop reads).
  void Observe(const protocol::RobotStateMsg& s);
  mutable std::mutex stats_mutex_;
  LatencyStats inter_arrival_, age_;
  double tick_period_s_ = 0.0;
  std::chrono::steady_clock::time_point last_arrival_{};
  int64_t seen_tick_ = -1, period_ticks_ = 0;
  double seen_stamp_s_ = -1.0;
  uint64_t states_ = 0, missed_ = 0, stale_ = 0;
};

// This process's name on the ClientHealth topic: "<host>/<pid>".
std::string DefaultClientName();

// Episode calls on one world: reset with a seed, start, stop, and the status
// the server publishes.
class EpisodeClient {
 public:
  EpisodeClient(const protocol::Participant& participant, const std::string& world);
  // Each call returns the status the server published after handling the
  // request; throws sail::Error when no answer comes within timeout_s.
  protocol::EpisodeStatusMsg Reset(uint64_t seed, double timeout_s = 5.0);
  protocol::EpisodeStatusMsg Start(double timeout_s = 5.0);
  protocol::EpisodeStatusMsg Stop(double timeout_s = 5.0);
  // The newest status, waiting up to timeout_s for a first one.
  bool Latest(protocol::EpisodeStatusMsg* status, double timeout_s = 0.0);

 private:
  protocol::EpisodeStatusMsg Request(protocol::EpisodeAction action, uint64_t seed,
                                     double timeout_s);
  std::string world_;
  protocol::Publisher<protocol::EpisodeControlMsg> control_pub_;
  protocol::Subscriber<protocol::EpisodeStatusMsg> status_sub_;
  std::vector<protocol::EpisodeStatusMsg> inbox_;
  protocol::EpisodeStatusMsg latest_;
  bool have_status_ = false;
  uint64_t next_request_ = 0;
};

}  // namespace sail::client
