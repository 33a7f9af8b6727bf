#include "sail/server/world_runner.h"

#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <map>

#include "sail/common/check.h"
#include "sail/common/latency_stats.h"
#include "sail/protocol/topics.h"
#include "sail/server/renderer.h"

namespace sail::server {
namespace {

using Clock = std::chrono::steady_clock;
using protocol::EpisodeAction;
using protocol::EpisodeState;
using protocol::Qos;

// The clock topic is for people and tools; states carry their own stamps.
constexpr int64_t kClockPeriodTicks = 10;

double Seconds(Clock::duration d) { return std::chrono::duration<double>(d).count(); }

void AddTo(std::atomic<double>* a, double v) {
  a->store(a->load(std::memory_order_relaxed) + v, std::memory_order_relaxed);
}

template <size_t N>
void Fill(const Eigen::Vector3d& v, std::array<double, N>* out) {
  for (size_t i = 0; i < 3; ++i) (*out)[i] = v[static_cast<Eigen::Index>(i)];
}

void FillQuaternion(const Eigen::Matrix3d& r, std::array<double, 4>* out) {
  const Eigen::Quaterniond q(r);
  *out = {q.x(), q.y(), q.z(), q.w()};
}

// A gripper command in its delay line, with the stamp of the state it answered.
struct TimedGripper {
  GripperCommand command;
  double stamp_s = 0.0;
};

// The DDS side of one robot: its topics, pending commands and health.
struct RobotLink {
  int index = 0;
  std::string name;
  std::unique_ptr<protocol::Publisher<protocol::RobotStateMsg>> state_pub;
  std::unique_ptr<protocol::Subscriber<protocol::JointCommandMsg>> command_sub;
  std::map<int64_t, protocol::JointCommandMsg> pending;  // lockstep: commands for future ticks
  std::vector<protocol::JointCommandMsg> inbox;
  protocol::RobotStateMsg state_msg;
  protocol::RobotHealthMsg health;
  bool answered = false;  // lockstep: this tick's command has been handled
  // Injected latency: states and commands wait in delay lines (sim ticks).
  DelayLine<protocol::RobotStateMsg> state_line;
  DelayLine<protocol::JointCommandMsg> command_line;
  DelayLine<TimedGripper> gripper_line;
  std::unique_ptr<LatencySampler> state_sampler, command_sampler, gripper_sampler;
  std::vector<TimedGripper> due_grippers;
  std::vector<protocol::RobotStateMsg> due_states;
  std::vector<protocol::JointCommandMsg> due_commands;
  // Measured per stream: age of published states, sensing to actuation of
  // torques and of gripper commands (with the injected drops).
  LatencyStats state_age, actuation, gripper_actuation;
  bool watchdog_hold = false;  // no client: lockstep stops waiting for it
  uint64_t last_seq = 0;
  double last_valid_command_s = 0.0;
};

// The DDS side of one camera: topics and its render schedule (sim time).
struct CameraLink {
  int index = 0;
  std::string name, attached_to;
  double period_s = 0.0, next_due_s = 0.0;
  uint64_t seq = 0;
  std::unique_ptr<protocol::Publisher<protocol::ImageMsg>> image_pub, depth_pub;
  std::unique_ptr<protocol::Publisher<protocol::CameraInfoMsg>> info_pub;
  protocol::ImageMsg image, depth;
  protocol::CameraInfoMsg info;
  // Injected frame latency: captured frames wait here until their release tick.
  struct Frame {
    protocol::ImageMsg image, depth;
    protocol::CameraInfoMsg info;
  };
  const LatencySpec* latency = nullptr;  // null: published at capture
  std::unique_ptr<LatencySampler> sampler;
  DelayLine<Frame> line;
  std::vector<Frame> due;
  LatencyStats age;  // publication minus capture, and dropped frames
};

// The frame latency of a camera: its own entry, else the "" entry, else none.
const LatencySpec* CameraLatency(const std::map<std::string, LatencySpec>& specs,
                                 const std::string& camera) {
  auto it = specs.find(camera);
  if (it == specs.end()) it = specs.find("");
  return it == specs.end() || it->second.is_zero() ? nullptr : &it->second;
}

}  // namespace

struct WorldRunner::Impl {
  Impl(worlds::WorldSpec spec, const protocol::Participant& p, const RunnerConfig& c)
      : world(std::move(spec)),
        config(c),
        clock_pub(p, protocol::topics::Clock(world.name()), Qos::kSensor),
        objects_pub(p, protocol::topics::ObjectStates(world.name()), Qos::kSensor),
        status_pub(p, protocol::topics::EpisodeStatus(world.name()), Qos::kLatched),
        control_sub(p, protocol::topics::EpisodeControl(world.name()), Qos::kReliable),
        commands(p) {
    SAIL_THROW_UNLESS(c.command_timeout_s > 0, "command_timeout_s must be positive");
    SAIL_THROW_UNLESS(c.object_rate_hz > 0, "object_rate_hz must be positive");
    ValidateLatencySpec(c.state_latency, "state");
    ValidateLatencySpec(c.command_latency, "command");
    ValidateLatencySpec(c.gripper_latency, "gripper");
    for (const auto& [camera, latency] : c.camera_latency) {
      SAIL_THROW_UNLESS(camera.empty() || worlds::FindCamera(world.spec(), camera),
                        "camera latency for '" << camera << "': world '" << world.name()
                                               << "' has no such camera (it has: "
                                               << worlds::CameraNames(world.spec()) << ")");
      ValidateLatencySpec(latency, camera.empty() ? "camera" : "camera " + camera);
    }
    SAIL_THROW_UNLESS(
        c.image_encoding == "rgb8" || c.image_encoding == "jpeg" || c.image_encoding == "png",
        "image encoding must be rgb8, jpeg or png, got '" << c.image_encoding << "'");
    for (int i = 0; i < world.num_robots(); ++i) {
      RobotLink r;
      r.index = i;
      r.name = world.robot(i).name();
      r.health.robot = r.name;
      r.state_pub = std::make_unique<protocol::Publisher<protocol::RobotStateMsg>>(
          p, protocol::topics::RobotState(world.name(), r.name), Qos::kSensor);
      r.command_sub = std::make_unique<protocol::Subscriber<protocol::JointCommandMsg>>(
          p, protocol::topics::JointCommand(world.name(), r.name), Qos::kReliable);
      commands.Attach(*r.command_sub);
      robots.push_back(std::move(r));
    }
    commands.Attach(control_sub);
    if (c.render) {
      for (size_t i = 0; i < world.spec().cameras.size(); ++i) {
        const worlds::CameraSpec& camera = world.spec().cameras[i];
        CameraLink cam;
        cam.index = static_cast<int>(i);
        cam.name = camera.name;
        cam.attached_to =
            camera.attach_robot.empty() ? "" : camera.attach_robot + "/" + camera.attach_link;
        cam.period_s = 1.0 / camera.rate_hz;
        cam.latency = CameraLatency(config.camera_latency, camera.name);
        cam.image_pub = std::make_unique<protocol::Publisher<protocol::ImageMsg>>(
            p, protocol::topics::Image(world.name(), camera.name), Qos::kSensor);
        cam.info_pub = std::make_unique<protocol::Publisher<protocol::CameraInfoMsg>>(
            p, protocol::topics::CameraInfo(world.name(), camera.name), Qos::kSensor);
        if (c.publish_depth)
          cam.depth_pub = std::make_unique<protocol::Publisher<protocol::ImageMsg>>(
              p, protocol::topics::Depth(world.name(), camera.name), Qos::kSensor);
        cameras.push_back(std::move(cam));
      }
    }
  }

  // ------------------------------------------------------------ cameras

  // Renders every camera whose next frame is due at the current sim time
  // (the frame claims exactly this tick's time) and publishes it, at once or
  // after its injected latency; publishes delayed frames that are due now.
  void RenderDueCameras(RunnerStats* stats) {
    if (cameras.empty()) return;
    if (!renderer)
      renderer = std::make_unique<Renderer>(world, config.renderer);  // GL context on this thread
    const double t = world.time_s();
    for (CameraLink& c : cameras) {
      PublishDueFrames(c);
      if (t + 1e-9 < c.next_due_s) continue;
      while (c.next_due_s <= t + 1e-9) c.next_due_s += c.period_s;
      const auto start = Clock::now();
      // Depth only when published; segmentation is not a topic.
      RenderOutputs outputs;
      outputs.depth = c.depth_pub != nullptr;
      outputs.segmentation = false;
      renderer->Render(world, c.index, &frame, outputs);
      const CameraModel model = renderer->Camera(world, c.index);
      ++c.seq;
      c.image.camera = c.name;
      c.image.episode = episode;
      c.image.tick = world.tick();
      c.image.stamp_s = t;
      c.image.seq = c.seq;
      c.image.width = static_cast<uint32_t>(frame.width_px);
      c.image.height = static_cast<uint32_t>(frame.height_px);
      c.image.encoding = config.image_encoding;
      if (config.image_encoding == "rgb8") {
        c.image.data = frame.rgb;
      } else {
        EncodeImage(frame, config.image_encoding, &c.image.data);
      }
      if (c.depth_pub) {
        c.depth = c.image;
        c.depth.encoding = "32FC1";
        c.depth.data.resize(frame.depth_m.size() * sizeof(float));
        std::memcpy(c.depth.data.data(), frame.depth_m.data(), c.depth.data.size());
      }
      c.info.camera = c.name;
      c.info.tick = world.tick();
      c.info.stamp_s = t;
      c.info.width = static_cast<uint32_t>(model.width_px);
      c.info.height = static_cast<uint32_t>(model.height_px);
      c.info.fx = model.fx;
      c.info.fy = model.fy;
      c.info.cx = model.cx;
      c.info.cy = model.cy;
      c.info.near_m = model.near_m;
      c.info.far_m = model.far_m;
      Fill(model.pose.translation(), &c.info.position_m);
      FillQuaternion(model.pose.linear(), &c.info.orientation_xyzw);
      c.info.attached_to = c.attached_to;
      if (!c.sampler) {
        PublishFrame(c, c.image, c.depth, c.info);
      } else {
        const LatencySampler::Draw d = c.sampler->Next();
        if (d.dropped) c.age.AddDropped();
        if (!d.dropped) {
          c.line.Push(world.tick() + DelayTicks(d.delay_s, world.dt_s()),
                      CameraLink::Frame{c.image, c.depth, c.info});
          PublishDueFrames(c);  // a zero delay this time: at once
        }
      }
      AddTo(&stats->render_time_s, Seconds(Clock::now() - start));
      stats->frames.fetch_add(1, std::memory_order_relaxed);
    }
  }

  void PublishFrame(CameraLink& c, const protocol::ImageMsg& image, const protocol::ImageMsg& depth,
                    const protocol::CameraInfoMsg& info) {
    c.age.Add(world.time_s() - image.stamp_s);
    c.image_pub->Publish(image);
    if (c.depth_pub) c.depth_pub->Publish(depth);
    c.info_pub->Publish(info);
  }

  void PublishDueFrames(CameraLink& c) {
    if (!c.sampler) return;
    c.due.clear();
    c.line.PopDue(world.tick(), &c.due);
    for (const auto& f : c.due) PublishFrame(c, f.image, f.depth, f.info);
  }

  // ------------------------------------------------------------ publishing

  // The robot's state now, as a message (tick and stamp of this instant).
  protocol::RobotStateMsg MeasureRobotState(const RobotLink& r) {
    const RobotState s = world.robot(r.index).State();
    protocol::RobotStateMsg m;
    m.robot = r.name;
    m.episode = episode;
    m.tick = world.tick();
    m.stamp_s = world.time_s();
    m.q_rad.assign(s.q_rad.data(), s.q_rad.data() + s.q_rad.size());
    m.qd_rad_s.assign(s.qd_rad_s.data(), s.qd_rad_s.data() + s.qd_rad_s.size());
    m.tau_nm.assign(s.tau_nm.data(), s.tau_nm.data() + s.tau_nm.size());
    Fill(s.ee_pose.translation(), &m.ee_position_m);
    FillQuaternion(s.ee_pose.linear(), &m.ee_orientation_xyzw);
    for (int i = 0; i < 6; ++i) m.ee_twist[static_cast<size_t>(i)] = s.ee_twist[i];
    m.gripper_width_m = s.gripper_width_m;
    m.gripper_setpoint_m = s.gripper_setpoint_m;
    m.safe_stop = s.safe_stop;
    return m;
  }

  // Once per control tick of a running episode: the state measured now goes
  // through the state delay line; what is due is published, asking for this
  // tick's command (tick = now, stamp = when it was measured). A dropped or
  // not yet arrived sample leaves the last delivered one in place.
  void PublishRobotState(RobotLink& r) {
    protocol::RobotStateMsg now = MeasureRobotState(r);
    if (!r.state_sampler) {
      r.state_msg = std::move(now);
    } else {
      const int64_t k = world.tick();
      const LatencySampler::Draw d = r.state_sampler->Next();
      if (d.dropped) {
        ++r.health.states_dropped;
        r.state_age.AddDropped();
      }
      if (!d.dropped) r.state_line.Push(k + DelayTicks(d.delay_s, world.dt_s()), std::move(now));
      r.due_states.clear();
      if (r.state_line.PopDue(k, &r.due_states) > 0) r.state_msg = std::move(r.due_states.back());
      r.state_msg.tick = k;
    }
    r.state_age.Add(world.time_s() - r.state_msg.stamp_s);
    r.state_pub->Publish(r.state_msg);
  }

  // Between episodes: the current state, no delay.
  void PublishCurrentState(RobotLink& r) {
    r.state_msg = MeasureRobotState(r);
    r.state_pub->Publish(r.state_msg);
  }

  void PublishObjects() {
    objects_msg.tick = world.tick();
    objects_msg.stamp_s = world.time_s();
    objects_msg.objects.resize(static_cast<size_t>(world.num_objects()));
    for (int i = 0; i < world.num_objects(); ++i) {
      const ObjectState s = world.object_state(i);
      auto& o = objects_msg.objects[static_cast<size_t>(i)];
      o.name = s.name;
      Fill(s.pose.translation(), &o.position_m);
      FillQuaternion(s.pose.linear(), &o.orientation_xyzw);
      for (int k = 0; k < 6; ++k) o.twist[static_cast<size_t>(k)] = s.twist[k];
    }
    objects_pub.Publish(objects_msg);
  }

  void PublishClock(const RunnerStats& stats) {
    clock_msg.world = world.name();
    clock_msg.tick = world.tick();
    clock_msg.sim_time_s = world.time_s();
    clock_msg.real_time_factor = stats.real_time_factor.load();
    clock_msg.late_ticks = static_cast<uint64_t>(stats.late_ticks.load());
    clock_pub.Publish(clock_msg);
  }

  void PublishStatus() {
    const EpisodeStatus s = world.status();
    status_msg.world = world.name();
    status_msg.last_request_id = last_request_id;
    status_msg.state = state;
    status_msg.episode = episode;
    status_msg.seed = s.seed;
    status_msg.tick = s.tick;
    status_msg.time_s = s.time_s;
    status_msg.t_max_s = s.t_max_s;
    status_msg.success = s.success;
    status_msg.message = message;
    status_msg.robots.clear();
    for (auto& r : robots) {
      r.health.safe_stop = world.robot(r.index).safe_stop();
      const LatencySummary a = r.actuation.Summary();
      r.health.actuation_latency_median_s = a.median_s;
      r.health.actuation_latency_p99_s = a.p99_s;
      r.health.actuation_latency_max_s = a.max_s;
      status_msg.robots.push_back(r.health);
    }
    status_msg.streams.clear();
    for (const auto& r : robots) {
      status_msg.streams.push_back(
          protocol::ToStreamHealth(r.name + "/state", r.state_age.Summary()));
      status_msg.streams.push_back(
          protocol::ToStreamHealth(r.name + "/command", r.actuation.Summary()));
      status_msg.streams.push_back(
          protocol::ToStreamHealth(r.name + "/gripper", r.gripper_actuation.Summary()));
    }
    for (const auto& c : cameras)
      status_msg.streams.push_back(protocol::ToStreamHealth(c.name + "/image", c.age.Summary()));
    status_pub.Publish(status_msg);
  }

  void PublishAll(const RunnerStats& stats) {
    for (auto& r : robots) PublishCurrentState(r);
    PublishObjects();
    PublishClock(stats);
    PublishStatus();
  }

  // ------------------------------------------------------------ episodes

  void ResetEpisode(uint64_t seed) {
    world.Reset(seed);
    ++episode;
    for (auto& c : cameras) {
      c.next_due_s = 0.0;
      c.line.Clear();
      c.age.Clear();
      c.sampler = c.latency
                      ? std::make_unique<LatencySampler>(
                            *c.latency, seed * 1000003ull + 2000 + static_cast<uint64_t>(c.index))
                      : nullptr;
    }
    for (auto& r : robots) {
      r.pending.clear();
      r.watchdog_hold = false;
      r.last_seq = 0;
      r.last_valid_command_s = 0.0;
      r.actuation.Clear();
      r.state_age.Clear();
      r.gripper_actuation.Clear();
      r.health = protocol::RobotHealthMsg{};
      r.health.robot = r.name;
      r.health.reason = "not commanded yet";
      r.command_sub->Take(&r.inbox);  // commands of the previous episode are void
      r.inbox.clear();
      // Latency draws follow from the episode seed: a stream per robot and kind.
      const uint64_t stream = 2 * static_cast<uint64_t>(r.index);
      r.state_line.Clear();
      r.command_line.Clear();
      r.gripper_line.Clear();
      r.gripper_sampler = config.gripper_latency.is_zero()
                              ? nullptr
                              : std::make_unique<LatencySampler>(
                                    config.gripper_latency,
                                    seed * 1000003ull + 1000 + static_cast<uint64_t>(r.index));
      r.state_sampler = config.state_latency.is_zero()
                            ? nullptr
                            : std::make_unique<LatencySampler>(config.state_latency,
                                                               seed * 1000003ull + stream + 1);
      r.command_sampler = config.command_latency.is_zero()
                              ? nullptr
                              : std::make_unique<LatencySampler>(config.command_latency,
                                                                 seed * 1000003ull + stream + 2);
      r.state_msg =
          MeasureRobotState(r);  // what a delayed stream shows until its first sample arrives
    }
    state = EpisodeState::kIdle;
  }

  void HandleControl() {
    control_inbox.clear();
    control_sub.Take(&control_inbox);
    for (const auto& c : control_inbox) {
      last_request_id = c.request_id;
      switch (c.action) {
        case EpisodeAction::kReset:
          ResetEpisode(c.seed);
          message = "reset with seed " + std::to_string(c.seed);
          break;
        case EpisodeAction::kStart:
          if (state == EpisodeState::kSucceeded || state == EpisodeState::kTimedOut) {
            message = "start refused: the episode has ended; reset first";
          } else {
            state = EpisodeState::kRunning;
            message = "started";
          }
          break;
        case EpisodeAction::kStop:
          if (state == EpisodeState::kRunning) state = EpisodeState::kStopped;
          for (auto& r : robots) {
            world.robot(r.index).EngageSafeStop();
            r.health.reason = "episode stopped";
          }
          message = "stopped";
          break;
        default:
          message = "unknown episode action " + std::to_string(static_cast<int>(c.action));
      }
    }
    // Answer at once: a client waits for this before it sends commands.
    if (!control_inbox.empty()) PublishStatus();
  }

  // ------------------------------------------------------------ commands

  void Hold(RobotLink& r, const std::string& reason) {
    world.robot(r.index).EngageSafeStop();
    if (r.health.reason != reason) status_dirty = true;
    r.health.reason = reason;
  }

  void Apply(RobotLink& r, const protocol::JointCommandMsg& c) {
    RobotCommand command;
    command.tau_nm = Eigen::Map<const Eigen::VectorXd>(c.tau_nm.data(),
                                                       static_cast<Eigen::Index>(c.tau_nm.size()));
    command.gripper = {c.gripper_width_m, c.gripper_speed_m_s, c.gripper_force_n};
    // A delayed gripper stream: the gripper keeps the command in effect.
    if (r.gripper_sampler) command.gripper = world.robot(r.index).gripper_command();
    const CommandCheck check = world.robot(r.index).SetCommand(command);
    r.last_seq = c.seq;
    if (check.accepted) {
      ++r.health.commands_accepted;
      if (std::isfinite(c.stamp_s) && c.stamp_s <= world.time_s()) {
        r.actuation.Add(world.time_s() - c.stamp_s);
        if (!r.gripper_sampler) r.gripper_actuation.Add(world.time_s() - c.stamp_s);
      }
      r.health.torques_clamped += static_cast<uint64_t>(check.clamped_joints);
      if (!r.health.reason.empty()) status_dirty = true;
      r.health.reason.clear();
      r.watchdog_hold = false;
      r.last_valid_command_s = world.time_s();
    } else {
      ++r.health.commands_rejected;
      message = "robot '" + r.name + "': command for tick " + std::to_string(c.tick) +
                " rejected: " + check.reason;
      Hold(r, "rejected command: " + check.reason);
      status_dirty = true;
    }
  }

  // A command answering tick k: applied now, or after the injected command
  // delay (a dropped one never acts; the previous command holds).
  void Accept(RobotLink& r, const protocol::JointCommandMsg& c, int64_t k) {
    if (r.gripper_sampler) {
      const LatencySampler::Draw d = r.gripper_sampler->Next();
      if (d.dropped) r.gripper_actuation.AddDropped();
      if (!d.dropped && std::isfinite(c.gripper_width_m) && std::isfinite(c.gripper_speed_m_s) &&
          std::isfinite(c.gripper_force_n))
        r.gripper_line.Push(
            k + DelayTicks(d.delay_s, world.dt_s()),
            TimedGripper{{c.gripper_width_m, c.gripper_speed_m_s, c.gripper_force_n}, c.stamp_s});
    }
    if (!r.command_sampler) {
      Apply(r, c);
      return;
    }
    r.last_seq = c.seq;
    const LatencySampler::Draw d = r.command_sampler->Next();
    if (d.dropped) {
      ++r.health.commands_dropped;
      r.actuation.AddDropped();
    }
    if (!d.dropped) r.command_line.Push(k + DelayTicks(d.delay_s, world.dt_s()), c);
  }

  // Every tick: delayed commands whose time has come act on the robot.
  void ApplyDueCommands() {
    for (auto& r : robots) {
      if (r.command_sampler) {
        r.due_commands.clear();
        r.command_line.PopDue(world.tick(), &r.due_commands);
        for (const auto& c : r.due_commands) Apply(r, c);
      }
      if (r.gripper_sampler) {
        r.due_grippers.clear();
        r.gripper_line.PopDue(world.tick(), &r.due_grippers);
        for (const TimedGripper& g : r.due_grippers)
          if (std::isfinite(g.stamp_s) && g.stamp_s <= world.time_s())
            r.gripper_actuation.Add(world.time_s() - g.stamp_s);
        if (!r.due_grippers.empty())
          world.robot(r.index).SetGripperCommand(r.due_grippers.back().command);
      }
    }
  }

  // Sorts what arrived for robot `r` at tick k: stale commands are rejected,
  // future ones kept, this tick's applied (lockstep); real time applies the newest.
  void TakeCommands(RobotLink& r, int64_t k) {
    r.inbox.clear();
    r.command_sub->Take(&r.inbox);
    for (auto& c : r.inbox) {
      if (c.robot != r.name) {
        ++r.health.commands_rejected;
        message =
            "command for robot '" + c.robot + "' arrived on the topic of '" + r.name + "'; dropped";
        status_dirty = true;
        continue;
      }
      if (c.seq != 0 && c.seq == r.last_seq) continue;  // a duplicate of what was applied
      if (config.clock == ClockMode::kRealTime) {
        Accept(r, c, k);
        r.answered = true;
      } else if (c.tick < k && r.watchdog_hold) {
        // A client is back: wait for this robot again from the next tick on.
        r.watchdog_hold = false;
        message = "robot '" + r.name + "' rejoined lockstep at tick " + std::to_string(k);
        status_dirty = true;
      } else if (c.tick < k) {
        ++r.health.commands_rejected;
        message = "robot '" + r.name + "': command for past tick " + std::to_string(c.tick) +
                  " (now " + std::to_string(k) + ") dropped";
        status_dirty = true;
      } else {
        r.pending[c.tick] = std::move(c);
      }
    }
    auto it = r.pending.find(k);
    if (it != r.pending.end()) {
      Accept(r, it->second, k);
      r.answered = true;
      r.pending.erase(r.pending.begin(), std::next(it));
    }
  }

  // Lockstep: wait until every robot with a client answered tick k, the
  // watchdog gives up on it, or we are told to stop.
  // Episode control is handled while waiting; false when it ended or reset
  // the episode, so tick k must not be stepped.
  bool GatherLockstep(int64_t k, const std::atomic<bool>& stop, RunnerStats* stats) {
    for (auto& r : robots) r.answered = false;
    const auto start = Clock::now();
    auto resend = start + std::chrono::duration_cast<Clock::duration>(
                              std::chrono::duration<double>(config.state_resend_s));
    while (!stop) {
      HandleControl();
      if (state != EpisodeState::kRunning || world.tick() != k) return false;
      bool waiting = false;
      for (auto& r : robots) {
        TakeCommands(r, k);
        waiting = waiting || (!r.answered && !r.watchdog_hold);
      }
      if (!waiting) break;
      if (status_dirty) {  // tell a waiting client at once why its command was refused
        PublishStatus();
        status_dirty = false;
      }
      const auto now = Clock::now();
      if (Seconds(now - start) > config.command_timeout_s) {
        for (auto& r : robots) {
          if (r.answered || r.watchdog_hold) continue;
          r.watchdog_hold = true;
          Hold(r, "no command for tick " + std::to_string(k) + " within " +
                      std::to_string(config.command_timeout_s) + " s (client gone?)");
          message = "robot '" + r.name + "' held by the watchdog";
        }
        break;
      }
      if (now >= resend) {
        for (auto& r : robots)
          if (!r.answered && !r.watchdog_hold)
            r.state_pub->Publish(r.state_msg);  // the same sample again
        resend += std::chrono::duration_cast<Clock::duration>(
            std::chrono::duration<double>(config.state_resend_s));
      }
      commands.Wait(std::min(config.state_resend_s, 0.005));
    }
    AddTo(&stats->wait_time_s, Seconds(Clock::now() - start));
    for (auto& r : robots)
      if (!r.answered && !r.watchdog_hold) Hold(r, "no command for tick " + std::to_string(k));
    return !stop;
  }

  void GatherRealTime(int64_t k) {
    for (auto& r : robots) {
      r.answered = false;
      TakeCommands(r, k);
      const bool silent = world.time_s() - r.last_valid_command_s > config.command_timeout_s;
      if (silent && !world.robot(r.index).safe_stop()) {
        Hold(r, "no valid command for " + std::to_string(config.command_timeout_s) + " s");
        message = "robot '" + r.name + "' held by the watchdog";
      }
    }
  }

  bool AllHeldByWatchdog() const {
    for (const auto& r : robots)
      if (!r.watchdog_hold) return false;
    return true;
  }

  SimWorld world;
  RunnerConfig config;
  std::vector<CameraLink> cameras;
  std::unique_ptr<Renderer> renderer;
  CameraImage frame;
  protocol::Publisher<protocol::ClockMsg> clock_pub;
  protocol::Publisher<protocol::ObjectStatesMsg> objects_pub;
  protocol::Publisher<protocol::EpisodeStatusMsg> status_pub;
  protocol::Subscriber<protocol::EpisodeControlMsg> control_sub;
  protocol::WaitSet commands;
  std::vector<RobotLink> robots;
  std::vector<protocol::EpisodeControlMsg> control_inbox;
  protocol::ClockMsg clock_msg;
  protocol::ObjectStatesMsg objects_msg;
  protocol::EpisodeStatusMsg status_msg;
  EpisodeState state = EpisodeState::kIdle;
  uint64_t last_request_id = 0;
  uint32_t episode = 0;
  std::string message;
  bool status_dirty = true;
};

WorldRunner::WorldRunner(worlds::WorldSpec spec, const protocol::Participant& participant,
                         const RunnerConfig& config)
    : impl_(std::make_unique<Impl>(std::move(spec), participant, config)) {}

WorldRunner::~WorldRunner() { Stop(); }

const std::string& WorldRunner::name() const { return impl_->world.name(); }

void WorldRunner::Stop() {
  stop_ = true;
  if (thread_.joinable()) thread_.join();
}

void WorldRunner::RecordRoundTrips(size_t capacity) {
  SAIL_THROW_UNLESS(!thread_.joinable(), "RecordRoundTrips must be called before Start");
  round_trips_.capacity = capacity;
  round_trips_.samples_us.clear();
  round_trips_.samples_us.reserve(capacity);
}

void WorldRunner::Start() {
  SAIL_THROW_UNLESS(!thread_.joinable(), "world '" << name() << "' is already running");
  stop_ = false;
  thread_ = std::thread([this] {
    Impl& m = *impl_;
    if (m.config.autostart) {
      m.ResetEpisode(m.config.seed);
      m.state = EpisodeState::kRunning;
      m.message = "started (autostart)";
    }
    m.PublishAll(stats_);
    const double dt = m.world.dt_s();
    const int period = m.world.spec().physics.control_period_ticks;
    const int object_period =
        period *
        std::max(1, static_cast<int>(std::lround(1.0 / (m.config.object_rate_hz * dt * period))));
    auto rtf_wall = Clock::now();
    double rtf_sim = m.world.time_s();
    auto pace_origin = Clock::now();
    long long pace_tick = m.world.tick();
    while (!stop_) {
      m.HandleControl();
      // Between episodes: keep the states visible and wait for control.
      if (m.state != EpisodeState::kRunning) {
        m.PublishAll(stats_);
        m.status_dirty = false;
        m.control_sub.Wait(m.config.idle_publish_period_s);
        pace_origin = Clock::now();
        pace_tick = m.world.tick();
        continue;
      }
      const int64_t k = m.world.tick();
      const auto tick_start = Clock::now();
      m.RenderDueCameras(&stats_);
      if (k % period == 0) {
        // Objects and clock first: a client woken by its robot's state finds
        // the same tick's object poses already sent.
        const auto publish_start = Clock::now();
        if (k % object_period == 0) m.PublishObjects();
        if (k % kClockPeriodTicks == 0) m.PublishClock(stats_);
        for (auto& r : m.robots) m.PublishRobotState(r);
        AddTo(&stats_.publish_time_s, Seconds(Clock::now() - publish_start));
        if (m.config.clock == ClockMode::kLockstep) {
          const auto wait_start = Clock::now();
          if (!m.GatherLockstep(k, stop_, &stats_)) continue;
          if (round_trips_.samples_us.size() < round_trips_.capacity)
            round_trips_.samples_us.push_back(
                static_cast<float>(1e6 * Seconds(Clock::now() - wait_start)));
        } else {
          m.GatherRealTime(k);
        }
      }
      m.ApplyDueCommands();
      const auto step_start = Clock::now();
      m.world.Step();
      const auto step_end = Clock::now();
      AddTo(&stats_.step_time_s, Seconds(step_end - step_start));
      stats_.ticks.fetch_add(1, std::memory_order_relaxed);
      AddTo(&stats_.tick_time_s, Seconds(step_end - tick_start));

      const EpisodeStatus status = m.world.status();
      if (status.done()) {
        m.state = status.success ? EpisodeState::kSucceeded : EpisodeState::kTimedOut;
        m.message = status.success ? "task succeeded" : "time limit reached";
        for (auto& r : m.robots) m.world.robot(r.index).EngageSafeStop();
        m.PublishAll(stats_);
        continue;
      }
      if (m.status_dirty || status.tick % 100 == 0) {
        m.PublishStatus();
        m.status_dirty = false;
      }
      // Real time (or a lockstep world nobody commands): pace to the wall clock.
      if (m.config.clock == ClockMode::kRealTime || m.AllHeldByWatchdog()) {
        const auto due =
            pace_origin + std::chrono::duration_cast<Clock::duration>(
                              std::chrono::duration<double>((m.world.tick() - pace_tick) * dt));
        const auto now = Clock::now();
        if (now >
            due + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(dt)))
          stats_.late_ticks.fetch_add(1, std::memory_order_relaxed);
        if (now < due)
          std::this_thread::sleep_until(due);  // not a waitset: unread commands would wake it
      } else {
        pace_origin = Clock::now();
        pace_tick = m.world.tick();
      }
      // Real-time factor over the last simulated second.
      if (m.world.time_s() - rtf_sim >= 1.0) {
        const auto now = Clock::now();
        stats_.real_time_factor = (m.world.time_s() - rtf_sim) / Seconds(now - rtf_wall);
        rtf_wall = now;
        rtf_sim = m.world.time_s();
      }
    }
  });
}

}  // namespace sail::server
