// `sail client`: drive one robot of a served world with the operational-space
// controller: hold, step, circle, or track a trajectory file at a speed
// factor, and print tracking statistics (the paper's "replay at different
// speeds and gains" experiment).
#include <algorithm>
#include <cstdio>
#include <fstream>
#include <memory>

#include "cli/client_run.h"
#include "cli/commands.h"
#include "cli/enum_option.h"
#include "cli/stream_table.h"
#include "sail/client/control_loop.h"
#include "sail/client/dds_episode.h"
#include "sail/client/trajectories.h"
#include "sail/common/check.h"
#include "sail/protocol/topics.h"
#include "sail/worlds/world_spec.h"

namespace sail::cli {

ClientRun DriveClient(const ClientOptions& o) {
  ClientRun run;
  const worlds::WorldSpec world = worlds::LoadWorldSpec(o.world);
  SAIL_THROW_UNLESS(!world.robots.empty(), "world '" << world.name << "' has no robot");
  const std::string robot_name = o.robot.empty() ? world.robots.front().name : o.robot;
  SAIL_THROW_UNLESS(worlds::FindRobot(world, robot_name),
                    "--robot " << robot_name << ": world '" << world.name
                               << "' has no such robot (it has: " << worlds::RobotNames(world)
                               << ")");

  protocol::Participant participant(MakeDdsConfig(o.dds));
  // The one robot this client drives, as an episode of the served world.
  client::DdsEpisodeConfig config;
  config.connect_timeout_s = o.connect_timeout_s;
  config.server_alive = o.server_alive;
  config.client_name = o.client_name;
  config.robots = {robot_name};
  // The reference does not depend on the objects: take their poses as they
  // come (at the server's --object-rate-hz) without waiting for each tick's.
  config.object_wait_s = 0.0;
  if (o.torque_rate_nm_s > 0) config.limits.torque_rate_nm_s = o.torque_rate_nm_s;
  config.cameras = o.cameras;
  client::DdsEpisode episode(participant, world, controller::GainsByName(o.controller), config);
  if (o.no_reset)
    episode.Join();
  else
    episode.Reset(o.seed);
  const Eigen::Isometry3d start = episode.Observe().arms.front().tcp_pose;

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

  client::ControlLoopOptions loop_options;
  loop_options.joint_limits = {episode.model(0).limits()};
  loop_options.measure_periods = o.clock == server::ClockMode::kRealTime;
  client::ControlLoop loop(&episode, {&targets}, loop_options);
  run.stats = loop.Run(duration);
  episode.ReportHealth();
  run.world = world.name;
  run.robot = robot_name;
  run.duration_s = duration;
  run.log = loop.log();
  run.stream = episode.stream_stats(0);
  run.client_streams = episode.health().streams;
  for (size_t i = 0; i < o.cameras.size(); ++i)
    run.cameras.push_back(
        {o.cameras[i], episode.camera(i).health().samples, episode.camera(i).zero_copy()});
  protocol::EpisodeStatusMsg status;
  if (episode.LatestStatus(&status, 0.5)) {
    for (const auto& h : status.robots)
      if (h.robot == robot_name) {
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
  std::printf("joint-limit contacts: %d\n", stats.joint_limit_hits);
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
  for (const ClientRun::Camera& c : run.cameras)
    std::printf("camera %s: %llu frames, %s\n", c.name.c_str(),
                static_cast<unsigned long long>(c.frames),
                c.in_place ? "read in place from shared memory (image_chunk)"
                           : "deserialised from the image topic");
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
  AddDdsOptions(cmd, &o->dds, "commander");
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
                "the server's clock: lockstep or realtime (the loop answers every state in "
                "both; in real time it runs at real-time priority where allowed and reports "
                "its measured period)");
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
