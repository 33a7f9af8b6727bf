// One world served behind its topics, advanced a tick at a time: episode
// control, sensors (cameras, object poses, clock, robot states through their
// injected latency), commands (gathered in lockstep or taken as they come,
// through their latency), physics, the task's judgement and pacing to the
// wall clock. The topics are an interface (world_topics.h), so every phase
// runs without DDS; WorldRunner runs a ServedWorld over DDS on a thread.
#pragma once

#include <atomic>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "sail/common/latency.h"
#include "sail/server/image_io.h"
#include "sail/server/renderer.h"
#include "sail/server/sim_world.h"
#include "sail/server/world_topics.h"

namespace sail::server {

enum class ClockMode {
  kLockstep,  // tick k advances once every commanded robot's command for tick k arrived
  kRealTime,  // ticks paced to the wall clock; the latest command applies
};

// The watchdog's defaults (`sail server --command-timeout-s`). Lockstep: how
// long the world waits for a tick's command before it holds the robot; sim
// time stands still meanwhile, so nothing acts on the robot and a slow
// inference is no danger. Real time: how long the last torques stay applied
// after commands stop. A real Franka's controller (libfranka) stops the arm
// with communication_constraints_violation after 20 missed 1 kHz commands
// (20 ms) and a bridge holds the last command for as long as it lets the
// arm run on; 50 ms is 25 of our 2 ms control periods: long enough for DDS
// jitter and a late control thread on a loaded 2-core host, and 10 times
// shorter than the lockstep wait.
constexpr double kLockstepCommandTimeout_s = 0.5;
constexpr double kRealTimeCommandTimeout_s = 0.05;
// The longest real-time watchdog a server accepts: for that long an arm
// whose client is gone runs on its last torques, so a longer one is no
// watchdog. Test rigs sharing two loaded cores use 1.5 s.
constexpr double kMaxRealTimeCommandTimeout_s = 5.0;

// The watchdog's default for a clock: one of the two above.
constexpr double DefaultCommandTimeout_s(ClockMode clock) {
  return clock == ClockMode::kRealTime ? kRealTimeCommandTimeout_s : kLockstepCommandTimeout_s;
}

// A command for a tick further ahead of the world than this (sim time) is
// rejected: clients answer the state they read, so a tick far ahead is a
// client's bug, and the commands kept for later ticks stay bounded.
constexpr double kMaxCommandLead_s = 1.0;

struct RunnerConfig {
  ClockMode clock = ClockMode::kLockstep;
  // Watchdog: a robot without a valid command for this long is held (safe
  // stop). Lockstep: wall time spent waiting for the command of one tick.
  // Real time: sim time since the last valid command acted, or wall time
  // since the last valid one arrived, whichever is longer.
  double command_timeout_s = kLockstepCommandTimeout_s;
  // Lockstep: re-publish the state of a tick whose command has not come after
  // this long (a best-effort state sample may have been lost).
  double state_resend_s = 0.02;
  bool autostart = false;  // start an episode with `seed` at once
  // ROS 2 layouts (`sail server --ros`): this world's sim time on rt/clock
  // (rosgraph_msgs/msg/Clock; one world of a server), and its cameras as ROS
  // camera drivers publish them: rt/<world>/<camera>/color/image_raw (rgb8
  // frames) and depth/image_raw (with publish_depth), sensor_msgs/msg/Image,
  // each with a sensor_msgs/msg/CameraInfo beside it (protocol/ros_layout.h).
  bool ros_clock = false;
  bool ros_images = false;
  uint64_t seed = 0;
  double idle_publish_period_s = 0.05;  // state rate (wall) while no episode runs
  // Privileged object poses, like a motion-capture system: published on the
  // control ticks closest to this rate.
  double object_rate_hz = 100.0;
  // Render every camera of the world at its rate and publish the frames
  // (and camera info); `publish_depth` adds a depth stream per camera.
  bool render = false;
  bool publish_depth = false;
  RendererOptions renderer;  // level-of-detail bound, culling
  ImageEncoding image_encoding = ImageEncoding::kRgb8;
  // Injected latency in sim time (drawn per sample from the episode seed):
  // a robot state measured at tick k reaches its topic at k + delay; a
  // command answering tick k acts from k + delay on. Lockstep still waits
  // for the command of every tick, so rollouts stay pure functions.
  LatencySpec state_latency;
  LatencySpec command_latency;
  // The gripper part of a command (width, speed, force) through its own
  // delay: it acts from k + delay, while the torques follow command_latency.
  LatencySpec gripper_latency;
  // Camera frames: rendered for the tick they claim (stamp), published
  // `delay` later; a dropped frame is never published (its seq is skipped).
  // Keyed by camera name; "" applies to every camera without its own entry.
  std::map<std::string, LatencySpec> camera_latency;
};

// Counters a benchmark or a person can read while the runner works.
struct RunnerStats {
  std::atomic<long long> ticks{0};
  std::atomic<long long> late_ticks{0};
  std::atomic<double> step_time_s{0.0};  // total time inside SimWorld::Step
  std::atomic<double> tick_time_s{0.0};  // total time of whole ticks (minus waiting for commands)
  std::atomic<double> wait_time_s{0.0};  // total time waiting for commands (lockstep)
  std::atomic<double> publish_time_s{0.0};  // total time publishing state, objects and clock
  std::atomic<double> real_time_factor{0.0};
  std::atomic<double> render_time_s{0.0};  // total time rendering and publishing frames
  std::atomic<long long> frames{0};
};

// Per control tick, lockstep: wall time from publishing the state to having
// every command (the round trip through the clients), in microseconds. Kept
// for the first `capacity` ticks; read it after Stop().
struct RoundTripLog {
  size_t capacity = 0;  // 0: not recorded
  std::vector<float> samples_us;
};

class ServedWorld {
 public:
  // `topics`, `stats` and `round_trips` outlive the ServedWorld. Throws
  // sail::Error for a bad config (timeouts, rates, latency specs, a camera
  // latency naming no camera of the world, an unknown image encoding).
  ServedWorld(worlds::WorldSpec spec, const RunnerConfig& config, WorldTopics* topics,
              RunnerStats* stats, RoundTripLog* round_trips);
  ~ServedWorld();
  ServedWorld(const ServedWorld&) = delete;
  ServedWorld& operator=(const ServedWorld&) = delete;

  // Before the first Tick: the autostart episode, and the first publication.
  void Begin();

  // One pass of the server loop. Between episodes: publish the current
  // states and wait up to idle_publish_period_s for control. In an episode:
  // the phases named at the top of this file, in that order, advancing the
  // world by one physics tick, unless the episode was stopped, reset or
  // ended, or `stop` was set, while it waited for commands.
  void Tick(const std::atomic<bool>& stop);

  // After the last Tick, on the thread that ticked: releases what is bound
  // to that thread (the renderer's GL context, whose display then ends with
  // its driver threads). A later Tick makes a new renderer.
  void End();

  const SimWorld& world() const;
  protocol::EpisodeState state() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace sail::server

namespace sail {
template <>
struct EnumNames<server::ClockMode> {
  static constexpr const char* kWhat = "clock";
  static constexpr std::array<std::pair<server::ClockMode, const char*>, 2> kNames = {
      {{server::ClockMode::kLockstep, "lockstep"}, {server::ClockMode::kRealTime, "realtime"}}};
};
}  // namespace sail
