// `sail server`: host one or more worlds behind the DDS topic contract.
#include <cmath>
#include <csignal>
#include <cstdio>
#include <iostream>
#include <optional>
#include <set>
#include <thread>

#include "cli/commands.h"
#include "cli/dds_options.h"
#include "cli/enum_option.h"
#include "sail/common/check.h"
#include "sail/protocol/shared_memory.h"
#include "sail/server/renderer.h"
#include "sail/server/world_runner.h"

namespace sail::cli {
namespace {

volatile std::sig_atomic_t g_stop = 0;
void OnSignal(int) { g_stop = 1; }

struct ServerOptions {
  std::vector<std::string> worlds{"franka_table"};
  server::ClockMode clock = server::ClockMode::kLockstep;
  DdsOptions dds;
  uint64_t seed = 0;
  bool autostart = false;
  bool ros = false;
  std::optional<double> command_timeout_s;  // none: the clock's default
  double object_rate_hz = 100.0;
  int spin_wait_us = 100;
  bool render = false, depth = false;
  server::ImageEncoding encoding = server::ImageEncoding::kRgb8;
  std::string render_threads = "auto";
  double render_lod_px = server::RendererOptions{}.lod_max_error_px;
  std::string state_latency, command_latency, gripper_latency;
  std::vector<std::string> camera_latency;  // [camera:]spec
  std::string latency_file;
  double duration_s = 0.0;
  double stats_period_s = 0.0;
  bool list = false;
};

void Run(const ServerOptions& o) {
  if (o.list) {
    for (const auto& w : worlds::BuiltinWorlds()) std::cout << w << "\n";
    return;
  }
  server::RunnerConfig config;
  config.clock = o.clock;
  // A given value is checked by the served world (positive, finite, at
  // most kMaxRealTimeCommandTimeout_s in real time).
  config.command_timeout_s = o.command_timeout_s.value_or(server::DefaultCommandTimeout_s(o.clock));
  config.object_rate_hz = o.object_rate_hz;
  config.render = o.render || o.depth;
  SAIL_THROW_UNLESS(std::isfinite(o.render_lod_px) && o.render_lod_px >= 0.0,
                    "--render-lod-px must be a number >= 0, got " << o.render_lod_px);
  config.renderer.lod_max_error_px = o.render_lod_px;
  config.publish_depth = o.depth;
  config.image_encoding = o.encoding;
  // A latency file first; options given on the command line override its streams.
  if (!o.latency_file.empty()) {
    const LatencyConfig file = LoadLatencyConfig(o.latency_file);
    config.state_latency = file.state;
    config.command_latency = file.command;
    config.gripper_latency = file.gripper;
    config.camera_latency = file.cameras;
  }
  if (!o.state_latency.empty()) config.state_latency = ParseLatencySpec(o.state_latency, "state");
  if (!o.command_latency.empty())
    config.command_latency = ParseLatencySpec(o.command_latency, "command");
  if (!o.gripper_latency.empty())
    config.gripper_latency = ParseLatencySpec(o.gripper_latency, "gripper");
  std::set<std::string> given;
  for (const std::string& entry : o.camera_latency) {
    // "front:fixed_s=0.03" for one camera, "fixed_s=0.03" for all others.
    const size_t colon = entry.find(':');
    const size_t eq = entry.find('=');
    const bool named = colon != std::string::npos && (eq == std::string::npos || colon < eq);
    const std::string camera = named ? entry.substr(0, colon) : "";
    const std::string spec = named ? entry.substr(colon + 1) : entry;
    SAIL_THROW_UNLESS(!given.count(camera),
                      "--camera-latency given twice for "
                          << (camera.empty() ? "all cameras" : "'" + camera + "'"));
    given.insert(camera);
    config.camera_latency[camera] =
        ParseLatencySpec(spec, camera.empty() ? "camera" : "camera " + camera);
  }
  config.autostart = o.autostart;
  config.ros_images = o.ros;
  config.seed = o.seed;
  protocol::DdsConfig dds = MakeDdsConfig(o.dds);
  dds.spin_wait_s = 1e-6 * o.spin_wait_us;
  // Load every world before serving any, so a bad file fails fast.
  std::vector<worlds::WorldSpec> specs;
  for (const auto& w : o.worlds) specs.push_back(worlds::LoadWorldSpec(w));
  // Rasteriser threads for every camera this process renders (checked even
  // when nothing is rendered).
  std::vector<worlds::CameraSpec> cameras;
  for (const auto& spec : specs)
    cameras.insert(cameras.end(), spec.cameras.begin(), spec.cameras.end());
  const int threads =
      server::ParseSoftwareRenderThreads(o.render_threads, cameras, "--render-threads");
  if (config.render && threads >= 0) server::SetSoftwareRenderThreads(threads);
  protocol::Participant participant(dds);
  // A frame must fit a shared-memory chunk, or its publication fails.
  if (participant.shared_memory() && config.render)
    for (const auto& spec : specs)
      for (const auto& c : spec.cameras) {
        const size_t bytes = static_cast<size_t>(c.width_px) * static_cast<size_t>(c.height_px) *
                             (config.publish_depth ? 4u : 3u);
        SAIL_THROW_UNLESS(bytes <= protocol::kMaxSharedMemorySampleBytes,
                          "world '" << spec.name << "', camera '" << c.name << "': its "
                                    << c.width_px << "x" << c.height_px << " frames (" << bytes
                                    << " bytes) are larger than the largest "
                                    << "shared-memory chunk ("
                                    << protocol::kMaxSharedMemorySampleBytes
                                    << " bytes, protocol/config/iceoryx-roudi.toml); serve "
                                       "them without --shm");
      }
  std::vector<std::unique_ptr<server::WorldRunner>> runners;
  for (auto& spec : specs) {
    server::RunnerConfig world_config = config;
    world_config.ros_clock = o.ros && runners.empty();  // ROS has one clock: the first world's
    runners.push_back(std::make_unique<server::WorldRunner>(spec, participant, world_config));
  }
  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);
  for (auto& r : runners) r->Start();
  std::cerr << "sail server: serving";
  for (auto& r : runners) std::cerr << " " << r->name();
  std::cerr << " on DDS domain " << dds.domain_id << " (" << EnumName(o.clock) << " clock, "
            << (dds.security_dir.empty() ? "open: any participant on the domain may command"
                                         : "secured, keys " + dds.security_dir)
            << (participant.shared_memory() ? "; same-host peers over shared memory" : "") << ")\n";
  const auto start = std::chrono::steady_clock::now();
  auto last_stats = start;
  while (!g_stop) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    const auto now = std::chrono::steady_clock::now();
    if (o.duration_s > 0 && std::chrono::duration<double>(now - start).count() >= o.duration_s)
      break;
    if (o.stats_period_s > 0 &&
        std::chrono::duration<double>(now - last_stats).count() >= o.stats_period_s) {
      last_stats = now;
      for (auto& r : runners) {
        const auto& s = r->stats();
        const double ticks = static_cast<double>(std::max(1LL, s.ticks.load()));
        std::fprintf(
            stderr,
            "%s: ticks %lld  rtf %.2f  step %.1f us  tick %.1f us  wait %.1f us  late %lld  frames "
            "%lld  render %.1f us/tick\n",
            r->name().c_str(), s.ticks.load(), s.real_time_factor.load(),
            1e6 * s.step_time_s / ticks, 1e6 * s.tick_time_s / ticks, 1e6 * s.wait_time_s / ticks,
            s.late_ticks.load(), s.frames.load(), 1e6 * s.render_time_s / ticks);
      }
    }
  }
  for (auto& r : runners) r->Stop();
  std::cerr << "sail server: stopped\n";
}

}  // namespace

void RegisterServerCommand(CLI::App& app) {
  auto o = std::make_shared<ServerOptions>();
  CLI::App* cmd =
      app.add_subcommand("server", "Host simulated worlds behind the DDS topic contract");
  cmd->add_option("--world", o->worlds, "World name or file; repeat to host several")
      ->capture_default_str();
  AddEnumOption(cmd, "--clock", &o->clock,
                "lockstep (advance when commands arrive) or realtime (wall-clock paced)");
  AddDdsOptions(cmd, &o->dds, "server");
  cmd->add_option("--seed", o->seed, "Seed of the first episode when --autostart")
      ->capture_default_str();
  cmd->add_flag("--autostart", o->autostart,
                "Start an episode at once instead of waiting for a start request");
  cmd->add_option("--command-timeout-s", o->command_timeout_s,
                  "Watchdog: hold a robot after this long without a valid command. Lockstep: "
                  "wall seconds the world waits for a tick's command (default 0.5; sim time "
                  "stands still meanwhile). Real time: seconds the last torques stay applied "
                  "(default 0.05, at most 5; libfranka stops a Franka after 20 missed 1 kHz "
                  "commands, docs/dds.md)");
  cmd->add_option("--object-rate-hz", o->object_rate_hz,
                  "Rate of the privileged object-state stream")
      ->capture_default_str();
  cmd->add_option("--spin-wait-us", o->spin_wait_us,
                  "Poll for a lockstep tick's commands this long before sleeping on a waitset "
                  "(a wake-up from the waitset costs tens of microseconds; polling holds a core "
                  "meanwhile, so 0 suits a host whose cores are all busy, as sail eval's "
                  "servers when its pairs outnumber the pairs of CPUs it may use; "
                  "docs/performance.md)")
      ->check(CLI::Range(0, 10000))
      ->capture_default_str();
  cmd->add_flag("--render", o->render,
                "Render every camera at its rate and publish frames and camera info");
  cmd->add_flag("--depth", o->depth, "Also publish depth frames (metres, 32FC1); implies --render");
  AddEnumOption(cmd, "--image-encoding", &o->encoding,
                "Camera frames: raw, or compressed by OpenCV");
  cmd->add_option("--render-lod-px", o->render_lod_px,
                  "Level-of-detail bound: each mesh is drawn at its coarsest level whose "
                  "geometric error spans at most this many pixels (0: full detail; "
                  "docs/rendering.md has cost and fidelity)")
      ->capture_default_str();
  cmd->add_option("--render-threads", o->render_threads,
                  "Threads of Mesa's software rasteriser besides the rendering one: auto (0 "
                  "when every camera has at most 128x128 pixels, else Mesa's default; "
                  "docs/performance.md has the measurements), mesa (one per core) or a count "
                  "(0: rasterise on the tick thread); no effect on a GPU")
      ->capture_default_str();
  cmd->add_option("--latency", o->latency_file,
                  "Latency file (YAML: state, command, gripper, cameras, inference -> SPEC; "
                  "experiments/latency/ has examples); the options below override its streams");
  cmd->add_option(
      "--state-latency", o->state_latency,
      "Injected robot-state delay, e.g. fixed_s=0.03,uniform_s=0.01,drop=0.01,burst=0.001:5 "
      "(also normal_s=, histogram=<file of seconds>)");
  cmd->add_option("--command-latency", o->command_latency,
                  "Injected command (actuation) delay of the torques, same syntax");
  cmd->add_option("--gripper-latency", o->gripper_latency,
                  "Injected delay of the gripper command (width, speed, force) apart from the "
                  "torques, same syntax");
  cmd->add_option("--camera-latency", o->camera_latency,
                  "Injected frame delay, [CAMERA:]SPEC (repeatable; without CAMERA: every camera "
                  "without its own); frames keep their capture stamp")
      ->take_all();
  cmd->add_option("--duration-s", o->duration_s,
                  "Stop after this many wall seconds (0: until Ctrl-C)")
      ->capture_default_str();
  cmd->add_option("--stats-period-s", o->stats_period_s,
                  "Print tick statistics this often (0: never)");
  cmd->add_flag("--ros", o->ros,
                "Also publish in ROS 2's layouts: rt/clock (rosgraph_msgs/msg/Clock, the first "
                "world's sim time, for use_sim_time) and, with --render, each camera as a ROS "
                "camera driver does: rt/<world>/<camera>/color/image_raw (sensor_msgs/msg/Image, "
                "rgb8 frames only) and color/camera_info (sensor_msgs/msg/CameraInfo), and with "
                "--depth depth/image_raw (32FC1 metres, +Inf where nothing was hit) and "
                "depth/camera_info; frame_id <world>/<camera>, the optical frame");
  cmd->add_flag("--list-worlds", o->list, "List the built-in worlds and exit");
  cmd->callback([o] { Run(*o); });
}

}  // namespace sail::cli
