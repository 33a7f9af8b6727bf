// Lockstep over DDS, measured: the world runs in this process (so its
// counters can be read), the client is a separate process holding every
// robot with gravity compensation over loopback. Prints the real-time factor,
// the physics step time, the server's own overhead per tick and the round
// trip (state out, command in) median and p99.
//
// usage: sail_bench_lockstep_dds [--shm] [world] [sim_seconds] [cameras] [render_threads]
//   --shm: server and client on DDS shared memory (iceoryx; needs a running
//   RouDi: scripts/shm.sh start).
//   cameras "two128" (or "two256"): replace the world's cameras by two
//   128x128 (256x256) cameras at 20 Hz, rendered, published and read by the
//   client (from image_chunk, in place, with --shm), and report the share of
//   time rendering and the frames the client got; render_threads as `sail
//   server --render-threads` (auto, mesa or a count; default auto).
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>

#include "../tests/integration/process.h"
#include "sail/common/process.h"
#include "sail/protocol/shared_memory.h"
#include "sail/server/renderer.h"
#include "sail/server/world_runner.h"

namespace {

// The client's lines about the frames of its cameras.
std::string ClientCameraLines(const std::string& log) {
  std::string lines;
  size_t at = 0;
  while ((at = log.find("gravity_client: camera ", at)) != std::string::npos) {
    const size_t end = log.find('\n', at);
    lines += "client " + log.substr(at + 16, end - at - 16) + "\n";
    at = end;
  }
  return lines;
}

}  // namespace

int main(int argc, char** argv) {
  sail::TuneAllocator();
  const bool shm = argc > 1 && std::string(argv[1]) == "--shm";
  if (shm) {
    --argc;
    ++argv;
    if (!sail::protocol::RouDiRunning()) {
      std::fprintf(stderr, "--shm needs a running iceoryx RouDi: scripts/shm.sh start\n");
      return 2;
    }
    ::setenv("SAIL_DDS_SHM", "1", 1);  // for the client process
  }
  if (argc > 1 && (std::string(argv[1]) == "-h" || std::string(argv[1]) == "--help")) {
    std::printf(
        "usage: %s [--shm] [world] [sim_seconds] [two128|two256] [render_threads]\n"
        "  --shm           server and client on DDS shared memory (a RouDi must run:\n"
        "                  scripts/shm.sh start)\n"
        "  world           a built-in world (default franka_table)\n"
        "  sim_seconds     simulated time to run in lockstep (default 5)\n"
        "  two128, two256  also render two 128x128 (256x256) cameras at 20 Hz and report\n"
        "                  their cost\n"
        "  render_threads  as sail server --render-threads: auto (default), mesa or a count\n"
        "environment: SAIL_BENCH_SPIN_US  how long the server polls for a command before\n"
        "  sleeping on the waitset, in microseconds (default 100, as sail server)\n",
        argv[0]);
    return 0;
  }
  const std::string world = argc > 1 ? argv[1] : "franka_table";
  const double seconds = argc > 2 ? std::atof(argv[2]) : 5.0;
  const std::string data = SAIL_BENCH_DATA_DIR;
  auto spec = sail::worlds::LoadWorldSpec(data + "/worlds/" + world + ".yaml");
  const std::string cameras = argc > 3 ? argv[3] : "";
  const bool render = cameras == "two128" || cameras == "two256";
  if (argc > 3 && !render) {
    std::fprintf(stderr, "cameras must be two128 or two256, got '%s'\n", cameras.c_str());
    return 2;
  }
  if (render) {
    spec.cameras.resize(2, spec.cameras.front());
    for (size_t i = 0; i < 2; ++i) {
      spec.cameras[i].name = "cam" + std::to_string(i);
      spec.cameras[i].width_px = spec.cameras[i].height_px = cameras == "two128" ? 128 : 256;
      spec.cameras[i].rate_hz = 20.0;
    }
    const int threads = sail::server::ParseSoftwareRenderThreads(argc > 4 ? argv[4] : "auto",
                                                                 spec.cameras, "render_threads");
    if (threads >= 0) sail::server::SetSoftwareRenderThreads(threads);
    std::printf("rasteriser threads: %s\n",
                threads < 0 ? "Mesa's default" : std::to_string(threads).c_str());
  }
  sail::protocol::DdsConfig dds;
  dds.domain_id = sail::testing::TestDomain();
  dds.config_file = data + "/protocol/config/cyclonedds-loopback.xml";
  dds.spin_wait_s = 100e-6;  // as `sail server`
  dds.shared_memory = shm;
  if (const char* spin = std::getenv("SAIL_BENCH_SPIN_US"))
    dds.spin_wait_s = 1e-6 * std::atof(spin);
  std::printf("server polls for commands up to %.0f us\n", 1e6 * dds.spin_wait_s);
  sail::protocol::Participant participant(dds);
  std::printf("transport: %s\n", participant.shared_memory() ? "shared memory (iceoryx)" : "UDP");
  sail::server::RunnerConfig config;
  config.autostart = true;
  config.seed = 1;
  config.command_timeout_s = 2.0;
  config.render = render;
  sail::server::WorldRunner runner(spec, participant, config);
  runner.RecordRoundTrips(1000000);
  runner.Start();
  // One client process for all robots (as one bimanual policy would be).
  std::vector<std::string> client_argv = {SAIL_GRAVITY_CLIENT, std::to_string(dds.domain_id), world,
                                          std::to_string(seconds), "exit"};
  for (const auto& r : spec.robots) client_argv.push_back(r.name + ":" + r.robot);
  // The client reads every camera's frames, as a vision policy's would.
  if (render)
    for (const auto& c : spec.cameras)
      client_argv.push_back("camera=" + c.name + ":" + std::to_string(c.width_px) + "x" +
                            std::to_string(c.height_px));
  sail::testing::ChildProcess client(client_argv, "/tmp/sail_bench_client.log");
  // Time only the commanded run: from the first tick to the last one the
  // client asked for (its own exit, after that, is not the server's time).
  struct Snapshot {
    std::chrono::steady_clock::time_point at;
    long long ticks;
    double step_s, tick_s, wait_s, publish_s, render_s;
    long long frames;
  };
  const auto snap = [&runner] {
    const auto& st = runner.stats();
    return Snapshot{std::chrono::steady_clock::now(),
                    st.ticks.load(),
                    st.step_time_s.load(),
                    st.tick_time_s.load(),
                    st.wait_time_s.load(),
                    st.publish_time_s.load(),
                    st.render_time_s.load(),
                    st.frames.load()};
  };
  while (runner.stats().ticks.load() == 0 && client.running()) usleep(100);
  const Snapshot first = snap();
  Snapshot last = first;
  while (client.running()) {
    usleep(1000);
    const Snapshot now = snap();
    if (now.ticks != last.ticks) last = now;
  }
  // A client that failed (a DDS configuration it could not load, say) ran
  // no episode: say so instead of printing figures of nothing.
  if (client.exit_code() != 0 || last.ticks <= first.ticks) {
    std::fprintf(stderr, "the client exited with code %d after %lld ticks; its log (%s):\n%s\n",
                 client.exit_code(), last.ticks - first.ticks, client.log_path().c_str(),
                 client.log().c_str());
    return 1;
  }
  const double wall_s = std::chrono::duration<double>(last.at - first.at).count();
  const double ticks = static_cast<double>(last.ticks - first.ticks);
  const double sim_s = ticks * spec.physics.dt_s;
  const double render_s = last.render_s - first.render_s;
  const long long frames = last.frames - first.frames;
  const double step_s = last.step_s - first.step_s, tick_s = last.tick_s - first.tick_s,
               wait_s = last.wait_s - first.wait_s, publish_s = last.publish_s - first.publish_s;
  runner.Stop();
  std::vector<float> rt = runner.round_trips().samples_us;
  if (!rt.empty()) rt.erase(rt.begin());  // the first waited for the client to start
  std::sort(rt.begin(), rt.end());
  const double step_us = 1e6 * step_s / ticks;
  const double overhead_us = 1e6 * (tick_s - step_s - wait_s) / ticks;
  std::printf("world %s, %zu robot(s), control every %d tick(s) of %.1f ms\n", world.c_str(),
              spec.robots.size(), spec.physics.control_period_ticks, 1e3 * spec.physics.dt_s);
  std::printf("lockstep over DDS: %.2f s sim in %.2f s wall = %.2fx real time\n", sim_s, wall_s,
              sim_s / wall_s);
  std::printf("physics step (SimWorld::Step): %.1f us per tick\n", step_us);
  std::printf("server overhead (not step, not waiting): %.1f us per tick = %.0f%% of the step\n",
              overhead_us, 100.0 * overhead_us / step_us);
  std::printf("  of which publishing state, objects and clock: %.1f us per tick\n",
              1e6 * publish_s / ticks);
  std::printf("waiting for commands: %.1f us per tick; outside ticks: %.1f us per tick\n",
              1e6 * wait_s / ticks, 1e6 * (wall_s - tick_s) / ticks);
  if (render) std::printf("%s", ClientCameraLines(client.log()).c_str());
  if (render)
    std::printf(
        "rendering: %lld frames, %.2f ms per frame, %.1f us per tick = %.0f%% of the physics step "
        "time\n",
        frames, 1e3 * render_s / std::max(1LL, frames), 1e6 * render_s / ticks,
        100.0 * render_s / step_s);
  double mean_us = 0;
  for (float v : rt) mean_us += v / static_cast<double>(rt.size());
  if (!rt.empty())
    std::printf(
        "round trip state->command (incl. client compute): median %.1f us, mean %.1f us, p99 %.1f "
        "us, max "
        "%.1f us (%zu)\n",
        rt[rt.size() / 2], mean_us, rt[rt.size() * 99 / 100], rt.back(), rt.size());
  return 0;
}
