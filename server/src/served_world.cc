#include "sail/server/served_world.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <map>
#include <sstream>
#include <thread>

#include "sail/common/check.h"
#include "sail/common/latency_stats.h"
#include "sail/server/image_io.h"

namespace sail::server {
namespace {

using Clock = std::chrono::steady_clock;
using protocol::EpisodeAction;
using protocol::EpisodeState;

// The clock topic is for people and tools; states carry their own stamps.
constexpr int64_t kClockPeriodTicks = 10;

// A number as a message prints it ("0.05", "1").
std::string Text(double v) {
  std::ostringstream t;
  t << v;
  return t.str();
}

double Seconds(Clock::duration d) { return std::chrono::duration<double>(d).count(); }

Clock::duration Duration(double s) {
  return std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(s));
}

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

// A gripper command on its own delayed stream, with the stamp of the state it answered.
struct TimedGripper {
  GripperCommand command;
  double stamp_s = 0.0;
};

// One robot as served: its streams, pending commands and health.
struct ServedRobot {
  int index = 0;
  std::string name;
  std::map<int64_t, protocol::JointCommandMsg> pending;  // lockstep: commands for future ticks
  std::vector<ReceivedCommand> inbox;
  protocol::RobotStateMsg state_msg;  // the sample the state topic shows now
  protocol::RobotHealthMsg health;
  bool answered = false;  // lockstep: this tick's command has been handled
  // Injected latency (sim ticks): measured states, commands and, apart from
  // the torques when it has its own latency, the gripper part of commands.
  DelayedStream<protocol::RobotStateMsg> states;
  DelayedStream<protocol::JointCommandMsg> commands;
  DelayedStream<TimedGripper> grippers;
  // Measured per stream: age of published states, sensing to actuation of
  // torques and of gripper commands (with the injected drops).
  LatencyStats state_age, actuation, gripper_actuation;
  bool watchdog_hold = false;  // no client: lockstep stops waiting for it
  // The seq of each writer's last command taken this episode: a resend
  // (the same writer and seq) is taken once.
  std::map<uint64_t, uint64_t> last_seq_by_writer;
  // The watchdog's clocks: the sim time at which the last valid command
  // acted, and the wall time at which the last valid command arrived (or
  // the reset). Real time holds the robot when either is too old, so a
  // server that falls behind the wall clock lets the last torques act no
  // longer in wall time either.
  double last_valid_command_s = 0.0;
  std::chrono::steady_clock::time_point last_valid_command_wall{};
};

// One camera as served: its render schedule (sim time) and frame stream.
struct ServedCamera {
  int index = 0;
  std::string name, attached_to;
  double period_s = 0.0, next_due_s = 0.0;
  uint64_t seq = 0;
  const LatencySpec* latency = nullptr;  // null: published at capture
  struct Frame {
    protocol::ImageMsg image, depth;
    protocol::CameraInfoMsg info;
  };
  DelayedStream<Frame> frames;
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

struct ServedWorld::Impl {
  Impl(worlds::WorldSpec spec, const RunnerConfig& c, WorldTopics* t, RunnerStats* s,
       RoundTripLog* rt)
      : world(std::move(spec)), config(c), topics(*t), stats(*s), round_trips(*rt) {
    SAIL_THROW_UNLESS(c.command_timeout_s > 0 && std::isfinite(c.command_timeout_s),
                      "command_timeout_s must be positive and finite, got " << c.command_timeout_s);
    SAIL_THROW_UNLESS(
        c.clock != ClockMode::kRealTime || c.command_timeout_s <= kMaxRealTimeCommandTimeout_s,
        "command_timeout_s " << c.command_timeout_s
                             << " s in real time: the last torques of a robot whose client is "
                                "gone would stay applied that long; at most "
                             << kMaxRealTimeCommandTimeout_s << " s (the default is "
                             << kRealTimeCommandTimeout_s << " s)");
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
    for (int i = 0; i < world.num_robots(); ++i) {
      ServedRobot r;
      r.index = i;
      r.name = world.robot(i).name();
      r.health.robot = r.name;
      robots.push_back(std::move(r));
    }
    if (c.render) {
      for (size_t i = 0; i < world.spec().cameras.size(); ++i) {
        const worlds::CameraSpec& camera = world.spec().cameras[i];
        ServedCamera cam;
        cam.index = static_cast<int>(i);
        cam.name = camera.name;
        cam.attached_to =
            camera.attach_robot.empty() ? "" : camera.attach_robot + "/" + camera.attach_link;
        cam.period_s = 1.0 / camera.rate_hz;
        cam.latency = CameraLatency(config.camera_latency, camera.name);
        cameras.push_back(std::move(cam));
      }
    }
    const double dt = world.dt_s();
    control_period = world.spec().physics.control_period_ticks;
    object_period =
        control_period *
        std::max(1, static_cast<int>(std::lround(1.0 / (c.object_rate_hz * dt * control_period))));
  }

  // ============================================================ the tick

  void Tick(const std::atomic<bool>& stop) {
    // Episode control: reset, start and stop requests.
    HandleControl();
    if (state != EpisodeState::kRunning) {
      Idle();
      return;
    }
    const int64_t k = world.tick();
    const auto tick_start = Clock::now();
    // Sensors: camera frames due at this instant; at a control tick, object
    // poses, the clock and robot states, through their latency.
    RenderDueCameras();
    if (k % control_period == 0) {
      PublishSensors(k);
      // Commands answering tick k: lockstep waits for them.
      if (!GatherCommands(k, stop)) return;  // ended, reset or stopped meanwhile
    }
    // Commands whose injected delay ends now act on the robots.
    ApplyArrivedCommands();
    // Physics.
    StepPhysics(tick_start);
    // The task's judgement: the episode may end here.
    if (JudgeEpisode()) return;
    // Real time, or a lockstep world nobody commands: pace to the wall clock.
    Pace();
  }

  // ------------------------------------------------------------ idle

  // Between episodes: keep the states visible and wait for control.
  void Idle() {
    PublishAll();
    status_dirty = false;
    topics.WaitForControl(config.idle_publish_period_s);
    RestartPacing();
  }

  // ------------------------------------------------------------ cameras

  // Renders every camera whose next frame is due at the current sim time
  // (the frame claims exactly this tick's time) and sends it through the
  // camera's latency; publishes the frames that arrive now.
  void RenderDueCameras() {
    if (cameras.empty()) return;
    if (!renderer)
      renderer = std::make_unique<Renderer>(world, config.renderer);  // GL context on this thread
    const double t = world.time_s();
    for (ServedCamera& c : cameras) {
      PublishArrivedFrames(c);
      if (t + 1e-9 < c.next_due_s) continue;
      while (c.next_due_s <= t + 1e-9) c.next_due_s += c.period_s;
      const auto start = Clock::now();
      if (!c.frames.Send(world.tick(), Capture(c))) c.age.AddDropped();
      PublishArrivedFrames(c);  // no latency, or a zero delay this time: at once
      AddTo(&stats.render_time_s, Seconds(Clock::now() - start));
      stats.frames.fetch_add(1, std::memory_order_relaxed);
    }
  }

  // Renders camera `c` now: image, depth when published, camera info.
  ServedCamera::Frame Capture(ServedCamera& c) {
    const double t = world.time_s();
    // Depth only when published; segmentation is not a topic.
    RenderOutputs outputs;
    outputs.depth = config.publish_depth;
    outputs.segmentation = false;
    renderer->Render(world, c.index, &frame, outputs);
    const CameraModel model = renderer->Camera(world, c.index);
    ServedCamera::Frame f;
    ++c.seq;
    f.image.camera = c.name;
    f.image.episode = episode;
    f.image.tick = world.tick();
    f.image.stamp_s = t;
    f.image.seq = c.seq;
    f.image.width = static_cast<uint32_t>(frame.width_px);
    f.image.height = static_cast<uint32_t>(frame.height_px);
    if (config.publish_depth) {
      // The same header as the image (its data not yet filled in).
      f.depth = f.image;
      f.depth.encoding = "32FC1";
      f.depth.data.resize(frame.depth_m.size() * sizeof(float));
      std::memcpy(f.depth.data.data(), frame.depth_m.data(), f.depth.data.size());
    }
    f.image.encoding = EnumName(config.image_encoding);
    EncodeImage(frame, config.image_encoding, &f.image.data);
    f.info.camera = c.name;
    f.info.tick = world.tick();
    f.info.stamp_s = t;
    f.info.width = static_cast<uint32_t>(model.width_px);
    f.info.height = static_cast<uint32_t>(model.height_px);
    f.info.fx = model.fx;
    f.info.fy = model.fy;
    f.info.cx = model.cx;
    f.info.cy = model.cy;
    f.info.near_m = model.near_m;
    f.info.far_m = model.far_m;
    Fill(model.pose.translation(), &f.info.position_m);
    FillQuaternion(model.pose.linear(), &f.info.orientation_xyzw);
    f.info.attached_to = c.attached_to;
    return f;
  }

  void PublishArrivedFrames(ServedCamera& c) {
    for (const ServedCamera::Frame& f : c.frames.Arrived(world.tick())) {
      c.age.Add(world.time_s() - f.image.stamp_s);
      topics.PublishFrame(c.index, f.image, config.publish_depth ? &f.depth : nullptr, f.info);
    }
  }

  // ------------------------------------------------------------ sensors

  // A control tick's sensors. Objects and clock first: a client woken by its
  // robot's state finds the same tick's object poses already sent.
  void PublishSensors(int64_t k) {
    const auto start = Clock::now();
    if (k % object_period == 0) PublishObjects();
    if (k % kClockPeriodTicks == 0) PublishClock();
    for (auto& r : robots) PublishRobotState(r);
    AddTo(&stats.publish_time_s, Seconds(Clock::now() - start));
  }

  // The robot's state now, as a message (tick and stamp of this instant).
  protocol::RobotStateMsg MeasureRobotState(const ServedRobot& r) {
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

  // Once per control tick of a running episode: the state measured now is
  // sent through the state latency, and the newest measurement that has
  // arrived is published, asking for this tick's command (tick = now, stamp
  // = when it was measured). A dropped or not yet arrived sample leaves the
  // last delivered one in place, and so does one that arrives after a newer
  // one (jitter reorders samples): like a DDS reader ordered by source
  // timestamp, the stream never goes back in time.
  void PublishRobotState(ServedRobot& r) {
    const int64_t k = world.tick();
    if (!r.states.Send(k, MeasureRobotState(r))) {
      ++r.health.states_dropped;
      r.state_age.AddDropped();
    }
    for (protocol::RobotStateMsg& m : r.states.Arrived(k))
      if (m.stamp_s >= r.state_msg.stamp_s) r.state_msg = std::move(m);
    r.state_msg.tick = k;
    r.state_age.Add(world.time_s() - r.state_msg.stamp_s);
    topics.PublishRobotState(r.index, r.state_msg);
  }

  // Between episodes: the current state, no latency.
  void PublishCurrentState(ServedRobot& r) {
    r.state_msg = MeasureRobotState(r);
    topics.PublishRobotState(r.index, r.state_msg);
  }

  // The latched description: the robots' models and limits, base poses,
  // the clock and gravity, the cameras' and objects' names.
  protocol::WorldDescriptionMsg Describe() const {
    const worlds::WorldSpec& spec = world.spec();
    protocol::WorldDescriptionMsg d;
    d.world = spec.name;
    Fill(spec.physics.gravity_m_s2, &d.gravity_m_s2);
    d.physics_dt_s = spec.physics.dt_s;
    d.control_period_ticks = spec.physics.control_period_ticks;
    d.command_timeout_s = config.command_timeout_s;
    d.lockstep = config.clock == ClockMode::kLockstep;
    for (int i = 0; i < world.num_robots(); ++i) {
      const SimRobot& robot = world.robot(i);
      const robots::RobotDescription& rd = robot.description();
      const robots::JointLimits& limits = robot.model().limits();
      protocol::RobotDescriptionMsg r;
      r.robot = robot.name();
      r.model = rd.name;
      r.base_link = rd.base_link;
      r.tool_link = rd.ee_link;
      for (int j = 0; j < robot.dof(); ++j)
        r.joints.push_back({robot.model().joint_names()[static_cast<size_t>(j)],
                            limits.lower_rad[j], limits.upper_rad[j], limits.velocity_rad_s[j],
                            limits.effort_nm[j]});
      const Eigen::Isometry3d& base = spec.robots[static_cast<size_t>(i)].base_pose;
      Fill(base.translation(), &r.base_position_m);
      FillQuaternion(base.linear(), &r.base_orientation_xyzw);
      r.gripper_max_width_m = rd.gripper.max_width_m;
      r.gripper_max_force_n = rd.gripper.max_force_n;
      r.gripper_max_speed_m_s = rd.gripper.max_speed_m_s;
      r.urdf_path = rd.urdf_path;
      r.urdf = robot.urdf().xml;
      d.robots.push_back(std::move(r));
    }
    for (const worlds::CameraSpec& c : spec.cameras) d.cameras.push_back(c.name);
    for (int i = 0; i < world.num_objects(); ++i) d.objects.push_back(world.object_state(i).name);
    for (const ArticulatedJoint& j : world.ArticulatedJoints()) d.joints.push_back(j.name);
    for (const ClothCorner& c : world.ClothCorners()) d.cloth_points.push_back(c.name);
    for (const MarkReading& m : world.MarkReadings()) d.marks.push_back(m.name);
    return d;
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
      for (int j = 0; j < 6; ++j) o.twist[static_cast<size_t>(j)] = s.twist[j];
    }
    objects_msg.joints.clear();
    for (const ArticulatedJoint& j : world.ArticulatedJoints())
      objects_msg.joints.push_back({j.name, j.position, j.velocity});
    objects_msg.cloth_points.clear();
    for (const ClothCorner& c : world.ClothCorners()) {
      protocol::ClothPointMsg p;
      p.name = c.name;
      Fill(c.position_m, &p.position_m);
      Fill(c.velocity_m_s, &p.velocity_m_s);
      objects_msg.cloth_points.push_back(p);
    }
    objects_msg.marks.clear();
    for (const MarkReading& m : world.MarkReadings()) {
      protocol::MarkMsg p;
      p.name = m.name;
      Fill(m.start_m, &p.start_m);
      Fill(m.end_m, &p.end_m);
      p.width_m = m.width_m;
      p.remaining = m.remaining;
      objects_msg.marks.push_back(p);
    }
    topics.PublishObjects(objects_msg);
  }

  void PublishClock() {
    clock_msg.world = world.name();
    clock_msg.tick = world.tick();
    clock_msg.sim_time_s = world.time_s();
    clock_msg.real_time_factor = stats.real_time_factor.load();
    clock_msg.late_ticks = static_cast<uint64_t>(stats.late_ticks.load());
    topics.PublishClock(clock_msg);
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
    status_msg.physics_dt_s = world.dt_s();
    status_msg.control_period_ticks = control_period;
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
    topics.PublishStatus(status_msg);
  }

  void PublishAll() {
    for (auto& r : robots) PublishCurrentState(r);
    PublishObjects();
    PublishClock();
    PublishStatus();
  }

  // ------------------------------------------------------------ episodes

  void ResetEpisode(uint64_t seed) {
    world.Reset(seed);
    ++episode;
    const double dt = world.dt_s();
    for (auto& c : cameras) {
      c.next_due_s = 0.0;
      c.age.Clear();
      c.frames.Reset(c.latency ? *c.latency : LatencySpec{},
                     LatencyStreamSeed(seed, LatencyStream::kCamera, c.index), dt);
    }
    for (auto& r : robots) {
      r.pending.clear();
      r.watchdog_hold = false;
      r.last_seq_by_writer.clear();
      r.last_valid_command_s = 0.0;
      r.last_valid_command_wall = std::chrono::steady_clock::now();
      r.actuation.Clear();
      r.state_age.Clear();
      r.gripper_actuation.Clear();
      r.health = protocol::RobotHealthMsg{};
      r.health.robot = r.name;
      r.health.reason = "not commanded yet";
      topics.TakeCommands(r.index, &r.inbox);  // commands of the previous episode are void
      r.inbox.clear();
      r.states.Reset(config.state_latency,
                     LatencyStreamSeed(seed, LatencyStream::kRobotState, r.index), dt);
      r.commands.Reset(config.command_latency,
                       LatencyStreamSeed(seed, LatencyStream::kRobotCommand, r.index), dt);
      r.grippers.Reset(config.gripper_latency,
                       LatencyStreamSeed(seed, LatencyStream::kGripper, r.index), dt);
      r.state_msg =
          MeasureRobotState(r);  // what a delayed stream shows until its first sample arrives
    }
    state = EpisodeState::kIdle;
  }

  void HandleControl() {
    control_inbox.clear();
    topics.TakeControl(&control_inbox);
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

  void Hold(ServedRobot& r, const std::string& reason) {
    world.robot(r.index).EngageSafeStop();
    if (r.health.reason != reason) status_dirty = true;
    r.health.reason = reason;
  }

  // A command acts on the robot (or is rejected, and the robot held).
  void Apply(ServedRobot& r, const protocol::JointCommandMsg& c) {
    RobotCommand command;
    command.tau_nm = Eigen::Map<const Eigen::VectorXd>(c.tau_nm.data(),
                                                       static_cast<Eigen::Index>(c.tau_nm.size()));
    command.gripper = {c.gripper_width_m, c.gripper_speed_m_s, c.gripper_force_n};
    // A gripper on its own delayed stream keeps the command in effect.
    if (r.grippers.delays()) command.gripper = world.robot(r.index).gripper_command();
    const CommandCheck check = world.robot(r.index).SetCommand(command);
    if (check.accepted) {
      ++r.health.commands_accepted;
      if (std::isfinite(c.stamp_s) && c.stamp_s <= world.time_s()) {
        r.actuation.Add(world.time_s() - c.stamp_s);
        if (!r.grippers.delays()) r.gripper_actuation.Add(world.time_s() - c.stamp_s);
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

  // A command answering tick k goes through the command latency (a dropped
  // one never acts; the command in effect holds), its gripper part through
  // the gripper latency when that has its own.
  void Accept(ServedRobot& r, protocol::JointCommandMsg&& c, int64_t k) {
    r.last_valid_command_wall = Clock::now();
    if (r.grippers.delays() &&
        !r.grippers.Send(
            k,
            TimedGripper{{c.gripper_width_m, c.gripper_speed_m_s, c.gripper_force_n}, c.stamp_s}))
      r.gripper_actuation.AddDropped();
    if (!r.commands.Send(k, std::move(c))) {
      ++r.health.commands_dropped;
      r.actuation.AddDropped();
    }
  }

  // Every tick: the commands that arrive now act on the robots.
  void ApplyArrivedCommands() {
    const int64_t k = world.tick();
    for (auto& r : robots) {
      for (const protocol::JointCommandMsg& c : r.commands.Arrived(k)) Apply(r, c);
      if (!r.grippers.delays()) continue;
      // A gripper command with a non-finite field never acts.
      const TimedGripper* newest = nullptr;
      for (const TimedGripper& g : r.grippers.Arrived(k)) {
        if (!std::isfinite(g.command.width_m) || !std::isfinite(g.command.speed_m_s) ||
            !std::isfinite(g.command.force_n))
          continue;
        if (std::isfinite(g.stamp_s) && g.stamp_s <= world.time_s())
          r.gripper_actuation.Add(world.time_s() - g.stamp_s);
        newest = &g;
      }
      if (newest) world.robot(r.index).SetGripperCommand(newest->command);
    }
  }

  // What is wrong with a command received on robot r's topic at tick k, or
  // "" when it may act: the robot's own name, a control tick at most
  // kMaxCommandLead_s ahead of the world (so commands kept for later are
  // bounded), a stamp in [0, the command's tick time], its number of
  // torques, and every value finite and within the limits the world
  // description publishes: |tau_nm[i]| <= the joint's effort, and for a
  // robot with a gripper a width in [0, max width], a speed in [0, max
  // speed] (0: the maximum) and a force in [0, max force]. A real arm's
  // controller refuses torques beyond its limits too (libfranka's reflexes),
  // so a client limits them, as the operational-space controller does.
  std::string CommandProblem(const ServedRobot& r, const protocol::JointCommandMsg& c,
                             int64_t k) const {
    const SimRobot& robot = world.robot(r.index);
    if (c.robot != r.name)
      return "addressed to robot '" + c.robot + "', sent on the topic of '" + r.name + "'";
    if (c.tick < 0 || c.tick % control_period != 0)
      return "tick " + std::to_string(c.tick) + " is not a control tick (a multiple of " +
             std::to_string(control_period) + " physics ticks)";
    if (c.tick - k > max_lead_ticks)
      return "tick " + std::to_string(c.tick) + " is more than " + Text(kMaxCommandLead_s) +
             " s ahead of the world (now tick " + std::to_string(k) + ")";
    if (!std::isfinite(c.stamp_s)) return "stamp_s is not finite (NaN or inf)";
    const double tick_time_s = static_cast<double>(c.tick) * world.dt_s();
    if (c.stamp_s < 0 || c.stamp_s > tick_time_s + 1e-9)
      return "stamp_s " + Text(c.stamp_s) + " is outside [0, " + Text(tick_time_s) +
             "] s (the sim time of the state it was computed from, at most its tick's)";
    if (c.tau_nm.size() != static_cast<size_t>(robot.dof()))
      return "tau_nm has " + std::to_string(c.tau_nm.size()) + " values, robot '" + r.name +
             "' has " + std::to_string(robot.dof()) + " joints";
    const Eigen::VectorXd& effort_nm = robot.model().limits().effort_nm;
    for (size_t i = 0; i < c.tau_nm.size(); ++i) {
      if (!std::isfinite(c.tau_nm[i]))
        return "tau_nm[" + std::to_string(i) + "] is not finite (NaN or inf)";
      const double limit_nm = effort_nm[static_cast<Eigen::Index>(i)];
      if (std::abs(c.tau_nm[i]) > limit_nm)
        return "tau_nm[" + std::to_string(i) + "] is " + Text(c.tau_nm[i]) +
               " N m, beyond the effort limit of joint '" + robot.model().joint_names()[i] + "', " +
               Text(limit_nm) + " N m (WorldDescription_ joints[].effort_nm)";
    }
    if (!std::isfinite(c.gripper_width_m)) return "gripper_width_m is not finite (NaN or inf)";
    if (!std::isfinite(c.gripper_speed_m_s) || c.gripper_speed_m_s < 0)
      return "gripper_speed_m_s must be finite and >= 0 (0: the gripper's maximum), got " +
             Text(c.gripper_speed_m_s);
    if (!std::isfinite(c.gripper_force_n) || c.gripper_force_n < 0)
      return "gripper_force_n must be finite and >= 0, got " + Text(c.gripper_force_n);
    const robots::GripperDescription& g = robot.description().gripper;
    if (!g.joints.empty()) {
      if (c.gripper_width_m < 0 || c.gripper_width_m > g.max_width_m)
        return "gripper_width_m " + Text(c.gripper_width_m) + " is outside [0, " +
               Text(g.max_width_m) + "] m (gripper_max_width_m)";
      if (c.gripper_speed_m_s > g.max_speed_m_s)
        return "gripper_speed_m_s " + Text(c.gripper_speed_m_s) + " is above the gripper's " +
               Text(g.max_speed_m_s) + " m/s (gripper_max_speed_m_s)";
      if (c.gripper_force_n > g.max_force_n)
        return "gripper_force_n " + Text(c.gripper_force_n) + " is above the gripper's " +
               Text(g.max_force_n) + " N (gripper_max_force_n)";
    }
    return "";
  }

  // A command that may not act: counted, the robot held with the reason
  // (EpisodeStatus robots[i].reason and message). In lockstep it answers the
  // tick the world is waiting for, so a client sending bad commands never
  // makes the world wait; the robot stays held until a valid one acts.
  void Reject(ServedRobot& r, const protocol::JointCommandMsg& c, const std::string& why) {
    ++r.health.commands_rejected;
    message =
        "robot '" + r.name + "': command for tick " + std::to_string(c.tick) + " rejected: " + why;
    Hold(r, "rejected command: " + why);
    status_dirty = true;
    r.answered = true;
  }

  // Sorts what arrived for robot `r` at tick k: invalid commands are
  // rejected, future ones kept, this tick's accepted. Lockstep: the first
  // command for a tick acts; a later one for a tick already answered is
  // ignored, before the step or after it (a client's resend). Real time
  // accepts every valid command as it comes.
  void TakeCommands(ServedRobot& r, int64_t k) {
    r.inbox.clear();
    topics.TakeCommands(r.index, &r.inbox);
    for (auto& [c, writer] : r.inbox) {
      const auto last = r.last_seq_by_writer.find(writer);
      if (c.seq != 0 && last != r.last_seq_by_writer.end() && last->second == c.seq)
        continue;  // a resend of what this writer's command was
      if (const std::string problem = CommandProblem(r, c, k); !problem.empty()) {
        Reject(r, c, problem);
        continue;
      }
      r.last_seq_by_writer[writer] = c.seq;
      if (config.clock == ClockMode::kRealTime) {
        Accept(r, std::move(c), k);
        r.answered = true;
      } else if (c.tick < k && r.watchdog_hold) {
        // A client is back: wait for this robot again from the next tick on.
        r.watchdog_hold = false;
        message = "robot '" + r.name + "' rejoined lockstep at tick " + std::to_string(k);
        status_dirty = true;
      } else if (c.tick < k) {
        // Lockstep stepped tick c.tick only once it was answered: a second
        // command for it.
        continue;
      } else if (c.tick > k || !r.answered) {
        r.pending.emplace(c.tick, std::move(c));  // the first for its tick is the one that acts
      }
    }
    auto it = r.pending.find(k);
    if (it != r.pending.end()) {
      Accept(r, std::move(it->second), k);
      r.answered = true;
      r.pending.erase(r.pending.begin(), std::next(it));
    }
  }

  // The commands answering control tick k. False when the episode ended, was
  // reset or `stop` was set while waiting, so tick k must not be stepped.
  bool GatherCommands(int64_t k, const std::atomic<bool>& stop) {
    if (config.clock == ClockMode::kRealTime) {
      GatherRealTime(k);
      return true;
    }
    const auto wait_start = Clock::now();
    if (!GatherLockstep(k, stop)) return false;
    if (round_trips.samples_us.size() < round_trips.capacity)
      round_trips.samples_us.push_back(
          static_cast<float>(1e6 * Seconds(Clock::now() - wait_start)));
    return true;
  }

  // Lockstep: wait until every robot with a client answered tick k, the
  // watchdog gives up on it, or we are told to stop. Episode control is
  // handled while waiting.
  bool GatherLockstep(int64_t k, const std::atomic<bool>& stop) {
    for (auto& r : robots) r.answered = false;
    const auto start = Clock::now();
    auto resend = start + Duration(config.state_resend_s);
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
          Hold(r, "no command for tick " + std::to_string(k) + " within " + timeout_text +
                      " s (client gone?)");
          message = "robot '" + r.name + "' held by the watchdog";
        }
        break;
      }
      if (now >= resend) {
        for (auto& r : robots)
          if (!r.answered && !r.watchdog_hold)
            topics.PublishRobotState(r.index, r.state_msg);  // the same sample again
        resend += Duration(config.state_resend_s);
      }
      topics.WaitForInput(std::min(config.state_resend_s, 0.005));
    }
    AddTo(&stats.wait_time_s, Seconds(Clock::now() - start));
    for (auto& r : robots)
      if (!r.answered && !r.watchdog_hold) Hold(r, "no command for tick " + std::to_string(k));
    return !stop;
  }

  // Real time: take what came; hold a robot whose valid commands stopped.
  void GatherRealTime(int64_t k) {
    for (auto& r : robots) {
      r.answered = false;
      TakeCommands(r, k);
      const bool silent =
          world.time_s() - r.last_valid_command_s > config.command_timeout_s ||
          Seconds(Clock::now() - r.last_valid_command_wall) > config.command_timeout_s;
      if (silent && !world.robot(r.index).safe_stop()) {
        Hold(r, "no valid command for " + timeout_text + " s");
        message = "robot '" + r.name + "' held by the watchdog";
      }
    }
  }

  bool AllHeldByWatchdog() const {
    for (const auto& r : robots)
      if (!r.watchdog_hold) return false;
    return true;
  }

  // ------------------------------------------------------------ step, judge, pace

  void StepPhysics(Clock::time_point tick_start) {
    const auto step_start = Clock::now();
    world.Step();
    const auto step_end = Clock::now();
    AddTo(&stats.step_time_s, Seconds(step_end - step_start));
    stats.ticks.fetch_add(1, std::memory_order_relaxed);
    AddTo(&stats.tick_time_s, Seconds(step_end - tick_start));
  }

  // True when the task succeeded or ran out of time: the robots are held and
  // everything published once more. Else the status goes out when it changed
  // and every 100 ticks.
  bool JudgeEpisode() {
    const EpisodeStatus status = world.status();
    if (status.done()) {
      state = status.success ? EpisodeState::kSucceeded : EpisodeState::kTimedOut;
      message = status.success ? "task succeeded" : "time limit reached";
      for (auto& r : robots) world.robot(r.index).EngageSafeStop();
      PublishAll();
      return true;
    }
    if (status_dirty || status.tick % 100 == 0) {
      PublishStatus();
      status_dirty = false;
    }
    return false;
  }

  void Pace() {
    const double dt = world.dt_s();
    if (config.clock == ClockMode::kRealTime || AllHeldByWatchdog()) {
      const auto due = pace_origin + Duration((world.tick() - pace_tick) * dt);
      const auto now = Clock::now();
      if (now > due + Duration(dt)) {
        // Behind by more than a tick (a slow step, or the watchdog's wait):
        // go on at 1x from now. Sim time never catches up by running faster
        // than the wall clock.
        stats.late_ticks.fetch_add(1, std::memory_order_relaxed);
        RestartPacing();
      } else if (now < due) {
        std::this_thread::sleep_until(due);  // not a wait on topics: unread commands would wake it
      }
    } else {
      RestartPacing();
    }
    // Real-time factor over the last simulated second.
    if (world.time_s() - rtf_sim_s >= 1.0) {
      const auto now = Clock::now();
      stats.real_time_factor = (world.time_s() - rtf_sim_s) / Seconds(now - rtf_wall);
      rtf_wall = now;
      rtf_sim_s = world.time_s();
    }
  }

  void RestartPacing() {
    pace_origin = Clock::now();
    pace_tick = world.tick();
  }

  SimWorld world;
  RunnerConfig config;
  // The watchdog's timeout as the hold reasons print it ("0.05").
  std::string timeout_text = Text(config.command_timeout_s);
  // kMaxCommandLead_s in whole ticks.
  int64_t max_lead_ticks = std::llround(kMaxCommandLead_s / world.dt_s());
  WorldTopics& topics;
  RunnerStats& stats;
  RoundTripLog& round_trips;
  int control_period = 1, object_period = 1;
  std::vector<ServedCamera> cameras;
  std::unique_ptr<Renderer> renderer;
  CameraImage frame;
  std::vector<ServedRobot> robots;
  std::vector<protocol::EpisodeControlMsg> control_inbox;
  protocol::ClockMsg clock_msg;
  protocol::ObjectStatesMsg objects_msg;
  protocol::EpisodeStatusMsg status_msg;
  EpisodeState state = EpisodeState::kIdle;
  uint64_t last_request_id = 0;
  uint32_t episode = 0;
  std::string message;
  bool status_dirty = true;
  // Pacing (wall clock against sim ticks) and the real-time factor.
  Clock::time_point pace_origin = Clock::now(), rtf_wall = Clock::now();
  long long pace_tick = 0;
  double rtf_sim_s = 0.0;
};

ServedWorld::ServedWorld(worlds::WorldSpec spec, const RunnerConfig& config, WorldTopics* topics,
                         RunnerStats* stats, RoundTripLog* round_trips) {
  SAIL_THROW_UNLESS(topics && stats && round_trips,
                    "ServedWorld needs its topics, stats and round-trip log");
  impl_ = std::make_unique<Impl>(std::move(spec), config, topics, stats, round_trips);
}

ServedWorld::~ServedWorld() = default;

void ServedWorld::End() { impl_->renderer.reset(); }

void ServedWorld::Begin() {
  Impl& m = *impl_;
  if (m.config.autostart) {
    m.ResetEpisode(m.config.seed);
    m.state = EpisodeState::kRunning;
    m.message = "started (autostart)";
  }
  m.topics.PublishDescription(m.Describe());
  m.PublishAll();
  m.RestartPacing();
  m.rtf_wall = Clock::now();
  m.rtf_sim_s = m.world.time_s();
}

void ServedWorld::Tick(const std::atomic<bool>& stop) { impl_->Tick(stop); }

const SimWorld& ServedWorld::world() const { return impl_->world; }

protocol::EpisodeState ServedWorld::state() const { return impl_->state; }

}  // namespace sail::server
