// `sail client`: drive one robot of a served world with the operational-space
// controller: hold, step, circle, or track a trajectory file at a speed
// factor, and print tracking statistics (the paper's "replay at different
// speeds and gains" experiment).
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>
#include <thread>

#include "cli/client_run.h"
#include "cli/commands.h"
#include "cli/enum_option.h"
#include "cli/stream_table.h"
#include "sail/client/control_loop.h"
#include "sail/client/dds_camera.h"
#include "sail/client/dds_robot.h"
#include "sail/client/trajectories.h"
#include "sail/common/check.h"
#include "sail/protocol/topics.h"
#include "sail/worlds/world_spec.h"

namespace sail::cli {
namespace {

controller::OscGains Gains(const std::string& name) { return controller::GainsByName(name); }

// Beside the control loop: receives the named cameras' frames (aged
// against the tick time of the newest state seen, so in lockstep up to one
// control period less than the injected delay) and publishes what this
// client experienced on ClientHealth every half second and once at the end.
class HealthReporter {
 public:
  HealthReporter(const protocol::Participant& p, const worlds::WorldSpec& world,
                 const client::DdsRobot* link, const std::vector<std::string>& cameras,
                 std::string name)
      : world_(world.name),
        name_(name.empty() ? client::DefaultClientName() : std::move(name)),
        dt_s_(world.physics.dt_s),
        link_(link),
        pub_(p, protocol::topics::ClientHealth(world.name), protocol::Qos::kLatched) {
    for (const std::string& c : cameras) {
      SAIL_THROW_UNLESS(worlds::FindCamera(world, c), "--camera "
                                                          << c << ": world '" << world.name
                                                          << "' has no such camera (it has: "
                                                          << worlds::CameraNames(world) << ")");
      cameras_.push_back(std::make_unique<client::DdsCamera>(p, world.name, c, 4));
    }
  }
  ~HealthReporter() { Stop(); }

  void Start(uint32_t episode) {
    episode_ = episode;
    for (auto& c : cameras_) c->SetEpisode(episode);
    stop_ = false;
    thread_ = std::thread([this] { Loop(); });
  }
  // Joins the thread and publishes the last report.
  void Stop() {
    if (!thread_.joinable()) return;
    stop_ = true;
    thread_.join();
    Publish();
  }
  std::vector<protocol::StreamHealthMsg> streams() const {
    std::vector<protocol::StreamHealthMsg> out = link_->stream_health();
    for (const auto& c : cameras_) out.push_back(c->health());
    return out;
  }
  uint64_t frames(size_t camera) const { return cameras_[camera]->health().samples; }

 private:
  void Loop() {
    auto last = std::chrono::steady_clock::now();
    while (!stop_) {
      // The newest state's tick time is where the client is.
      now_s_ = std::max(now_s_, static_cast<double>(link_->newest_tick()) * dt_s_);
      for (auto& c : cameras_) c->Poll(now_s_);
      if (std::chrono::steady_clock::now() - last > std::chrono::milliseconds(500)) {
        last = std::chrono::steady_clock::now();
        Publish();
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
  }
  void Publish() {
    protocol::ClientHealthMsg h;
    h.world = world_;
    h.client = name_;
    h.episode = episode_;
    h.time_s = now_s_;
    h.streams = streams();
    pub_.Publish(h);
  }

  std::string world_, name_;
  double dt_s_;
  const client::DdsRobot* link_;
  protocol::Publisher<protocol::ClientHealthMsg> pub_;
  std::vector<std::unique_ptr<client::DdsCamera>> cameras_;
  uint32_t episode_ = 0;
  double now_s_ = 0.0;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

}  // namespace

ClientRun DriveClient(const ClientOptions& o) {
  ClientRun run;
  const worlds::WorldSpec world = worlds::LoadWorldSpec(o.world);
  const worlds::RobotSpec* robot_spec = &world.robots.front();
  if (!o.robot.empty()) {
    robot_spec = nullptr;
    for (const auto& r : world.robots)
      if (r.name == o.robot) robot_spec = &r;
    SAIL_THROW_UNLESS(robot_spec, "world '" << world.name << "' has no robot '" << o.robot << "'");
  }
  const robots::RobotDescription description = robots::LoadRobotDescription(robot_spec->robot);
  robots::RobotModel model = robots::RobotModel::FromDescription(description);
  model.SetGravity(worlds::GravityInBase(world, *robot_spec));
  controller::OscLimits limits;
  if (o.torque_rate_nm_s > 0) limits.torque_rate_nm_s = o.torque_rate_nm_s;
  controller::OperationalSpaceController osc(
      model, Gains(o.controller), limits,
      robot_spec->initial_q_rad.value_or(description.home_q_rad));

  protocol::DdsConfig dds;
  dds.domain_id = o.domain >= 0 ? o.domain : protocol::DomainFromEnvironment(0);
  dds.config_file = o.dds_config;
  protocol::Participant participant(dds);
  client::DdsRobot robot(participant, world.name, robot_spec->name);
  robot.set_tick_period_s(world.physics.dt_s);
  client::EpisodeClient episode(participant, world.name);
  HealthReporter reporter(participant, world, &robot, o.cameras, o.client_name);
  // Wait for the server, then (unless told not to) reset the episode and
  // wait for its first state.
  const auto connect = [&](double timeout_s) {
    SAIL_THROW_UNLESS(robot.Connect(timeout_s, o.server_alive),
                      "no state from robot '"
                          << robot_spec->name << "' of world '" << world.name << "' within "
                          << timeout_s << " s: is 'sail server' running on domain " << dds.domain_id
                          << "?");
  };
  connect(o.connect_timeout_s);
  if (!o.no_reset) {
    robot.SetEpisode(episode.Reset(o.seed).episode);
    connect(10.0);
  }
  protocol::RobotStateMsg first;
  robot.Peek(&first, 1.0);
  const Eigen::Isometry3d start = client::ToolPose(first);

  // The reference: a file, a circle, a step, or holding still.
  std::vector<controller::TimedPose> poses;
  std::vector<double> widths;
  if (!o.track.empty()) {
    client::LoadTrajectoryCsv(o.track, &poses, &widths);
  } else if (o.circle_radius_m > 0) {
    poses = client::CircleTrajectory(start, o.circle_radius_m, o.circle_speed_m_s, o.circle_laps);
  } else if (!o.step_m.empty()) {
    SAIL_THROW_UNLESS(o.step_m.size() == 3, "--step-m needs dx,dy,dz");
    poses =
        client::StepTrajectory(start, Eigen::Vector3d(o.step_m[0], o.step_m[1], o.step_m[2]), 2.0);
  } else {
    poses = {{0.0, start}};
  }
  client::TrajectoryTarget targets(poses, widths, o.speed_factor, !o.no_feed_forward);
  const double duration = o.duration_s > 0 ? o.duration_s : targets.duration_s() + 1.0;
  // The episode this client reports on: the one it started, or the one
  // it joined.
  uint32_t episode_id = 0;
  protocol::EpisodeStatusMsg joined;
  if (!o.no_reset)
    episode_id = episode.Start().episode;
  else if (episode.Latest(&joined, 1.0))
    episode_id = joined.episode;
  reporter.Start(episode_id);

  client::ControlLoop loop(&robot, &model, &osc, &targets);
  run.stats = o.clock == server::ClockMode::kLockstep ? loop.RunLockstep(duration)
                                                      : loop.RunRealTime(duration, o.rate_hz);
  run.world = world.name;
  run.robot = robot_spec->name;
  run.duration_s = duration;
  run.log = loop.log();
  run.stream = robot.stream_stats();
  reporter.Stop();
  run.client_streams = reporter.streams();
  for (size_t i = 0; i < o.cameras.size(); ++i) run.frames.push_back(reporter.frames(i));
  protocol::EpisodeStatusMsg status;
  if (episode.Latest(&status, 0.5)) {
    for (const auto& h : status.robots)
      if (h.robot == robot_spec->name) {
        run.server_health = h;
        run.have_server_health = true;
      }
    run.server_streams = status.streams;
  }
  return run;
}

namespace {

void Run(const ClientOptions& o) {
  const ClientRun run = DriveClient(o);
  const client::TrackingStats& stats = run.stats;
  const double duration = run.duration_s;
  std::printf("%s/%s: %s controller%s, speed factor %.2f, %.2f s, %lld ticks\n", run.world.c_str(),
              run.robot.c_str(), o.controller.c_str(),
              o.no_feed_forward ? " (no feed-forward)" : "", o.speed_factor, duration,
              stats.samples);
  std::printf("tracking error: RMS %.2f mm, max %.2f mm; orientation RMS %.3f deg, max %.3f deg\n",
              1e3 * stats.rms_pos_m(), 1e3 * stats.max_pos_m, stats.rms_rot_rad() * 180 / M_PI,
              stats.max_rot_rad * 180 / M_PI);
  std::printf("joint-limit contacts: %d, safe-stop states: %d\n", stats.joint_limit_hits,
              stats.safe_stop_states);
  if (!stats.periods_s.empty()) {
    std::vector<double> p = stats.periods_s;
    std::sort(p.begin(), p.end());
    std::printf("control period: median %.3f ms, p99 %.3f ms, max %.3f ms\n", 1e3 * p[p.size() / 2],
                1e3 * p[p.size() * 99 / 100], 1e3 * p.back());
  }
  // What the robot experienced: the state stream as the client took it, and
  // sensing-to-actuation as the server measured it.
  const LatencySummary& ia = run.stream.inter_arrival;
  std::printf(
      "state stream (client): %llu states, inter-arrival median %.3f ms, p99 %.3f ms, max %.3f "
      "ms; %llu ticks missed, %llu stale\n",
      static_cast<unsigned long long>(run.stream.states), 1e3 * ia.median_s, 1e3 * ia.p99_s,
      1e3 * ia.max_s, static_cast<unsigned long long>(run.stream.ticks_missed),
      static_cast<unsigned long long>(run.stream.stale));
  if (run.have_server_health) {
    const protocol::RobotHealthMsg& h = run.server_health;
    std::printf(
        "actuation latency (server): median %.3f ms, p99 %.3f ms, max %.3f ms; %llu states and "
        "%llu commands dropped\n",
        1e3 * h.actuation_latency_median_s, 1e3 * h.actuation_latency_p99_s,
        1e3 * h.actuation_latency_max_s, static_cast<unsigned long long>(h.states_dropped),
        static_cast<unsigned long long>(h.commands_dropped));
  }
  // Every stream, as each side measured it.
  PrintStreamHeader(stdout);
  PrintStreams(stdout, "client", run.client_streams);
  PrintStreams(stdout, "server", run.server_streams);
  if (!o.log_csv.empty()) {
    std::ofstream out(o.log_csv);
    SAIL_THROW_UNLESS(out.good(), "cannot write '" << o.log_csv << "'");
    out << "t_s,target_x,target_y,target_z,reached_x,reached_y,reached_z,gripper_width_m\n";
    for (const auto& s : run.log)
      out << s.t_s << "," << s.target_m.x() << "," << s.target_m.y() << "," << s.target_m.z() << ","
          << s.reached_m.x() << "," << s.reached_m.y() << "," << s.reached_m.z() << ","
          << s.gripper_width_m << "\n";
  }
}

}  // namespace

void RegisterClientCommand(CLI::App& app) {
  auto o = std::make_shared<ClientOptions>();
  CLI::App* cmd = app.add_subcommand(
      "client",
      "Drive a served robot with the operational-space controller and report tracking errors");
  cmd->add_option("--world", o->world, "World name or file (as served)")->capture_default_str();
  cmd->add_option("--robot", o->robot, "Robot of the world (default: its first)");
  cmd->add_option("--domain", o->domain, "DDS domain id (default: $SAIL_DDS_DOMAIN or 0)");
  cmd->add_option("--dds-config", o->dds_config,
                  "Cyclone DDS XML (default: the loopback configuration)");
  cmd->add_option("--controller", o->controller,
                  "high (300/400), teleop (150/250) or sim (2000, damping 0.75)")
      ->capture_default_str();
  cmd->add_option("--torque-rate-nm-s", o->torque_rate_nm_s,
                  "Limit |dtau/dt| per joint (0: unlimited)");
  cmd->add_flag("--no-feed-forward", o->no_feed_forward, "Track poses only (zero target twist)");
  auto* track = cmd->add_option("--track", o->track,
                                "Trajectory CSV: t_s,x,y,z,qx,qy,qz,qw[,gripper_width_m]");
  auto* circle = cmd->add_option("--circle-radius-m", o->circle_radius_m,
                                 "Track a horizontal circle of this radius");
  cmd->add_option("--circle-speed-m-s", o->circle_speed_m_s, "Circle speed at speed factor 1")
      ->capture_default_str();
  cmd->add_option("--circle-laps", o->circle_laps, "Laps of the circle")->capture_default_str();
  auto* step = cmd->add_option("--step-m", o->step_m, "A step of the target by dx,dy,dz metres")
                   ->delimiter(',');
  track->excludes(circle)->excludes(step);
  circle->excludes(step);
  cmd->add_option("--speed-factor", o->speed_factor,
                  "c: waypoint intervals become c times the recorded ones (c < 1 is faster)")
      ->capture_default_str();
  cmd->add_option("--duration-s", o->duration_s,
                  "Sim time to run (default: the trajectory plus 1 s)");
  AddEnumOption(cmd, "--clock", &o->clock,
                "lockstep (answer every state) or realtime (own loop at --rate-hz)");
  cmd->add_option("--rate-hz", o->rate_hz, "Real-time control rate")->capture_default_str();
  cmd->add_flag("--no-reset", o->no_reset,
                "Do not reset and start the episode (join a running one)");
  cmd->add_option("--seed", o->seed, "Seed of the episode reset")->capture_default_str();
  cmd->add_option("--log-csv", o->log_csv, "Write target and reached positions per tick");
  cmd->add_option("--camera", o->cameras,
                  "Also receive this camera's frames and report their age and drops "
                  "(repeatable; the server needs --render)");
  cmd->add_option("--client-name", o->client_name,
                  "Name on the ClientHealth topic (default: host/pid)");
  cmd->callback([o] { Run(*o); });
}

}  // namespace sail::cli
