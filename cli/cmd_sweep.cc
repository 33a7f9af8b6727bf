// `sail sweep`: how tracking degrades with injected latency. For every delay
// of a grid and every controller, a lockstep `sail server` child process with
// that delay on one stream, and a client driving the robot around a circle
// over DDS; one CSV row per run and a plot of RMS error against delay.
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>

#include "cli/client_run.h"
#include "cli/commands.h"
#include "sail/common/check.h"
#include "sail/common/child_process.h"
#include "sail/common/progress.h"
#include "sail/plot/line_plot.h"

namespace sail::cli {
namespace {

struct SweepOptions {
  std::string world = "franka_table";
  std::string stream = "command";
  std::vector<double> delays_ms = {0, 5, 10, 20};
  std::vector<std::string> controllers = {"teleop", "high"};
  std::string jitter;  // added to every fixed delay, latency syntax
  double circle_radius_m = 0.1, circle_speed_m_s = 0.5, speed_factor = 1.0;
  int domain = -1;
  std::string out = "out/sweep";
};

struct SweepRow {
  double delay_ms = 0.0;
  std::string controller;
  client::TrackingStats stats;
  std::string error;  // why the run did not finish, if it did not
};

// "teleop" tracks poses only (as teleoperation does); the others use the
// spline's twist as feed-forward.
bool FeedForward(const std::string& controller) { return controller != "teleop"; }

SweepRow RunPoint(const SweepOptions& o, double delay_ms, const std::string& controller, int domain,
                  const std::string& log_path) {
  SweepRow row{delay_ms, controller, {}, ""};
  std::ostringstream spec;
  spec << "fixed_s=" << delay_ms / 1000.0;
  if (!o.jitter.empty()) spec << "," << o.jitter;
  ChildProcess server({SelfExecutable(), "server", "--clock", "lockstep", "--world", o.world,
                       "--domain", std::to_string(domain), "--command-timeout-s", "30",
                       "--" + o.stream + "-latency", spec.str()},
                      log_path);
  SAIL_THROW_UNLESS(server.started(), "sweep: cannot start 'sail server' (log " << log_path << ")");
  ClientOptions c;
  c.world = o.world;
  c.domain = domain;
  c.controller = controller;
  c.no_feed_forward = !FeedForward(controller);
  c.circle_radius_m = o.circle_radius_m;
  c.circle_speed_m_s = o.circle_speed_m_s;
  c.speed_factor = o.speed_factor;
  try {
    row.stats = DriveClient(c).stats;
  } catch (const Error& e) {
    // A server that refused the spec or died: say so with its log's reason.
    if (!server.running()) SAIL_THROW("sweep: 'sail server' stopped: " << server.log());
    row.error = e.what();
  }
  return row;
}

void WriteCsv(const std::vector<SweepRow>& rows, const SweepOptions& o, const std::string& path) {
  std::ofstream f(path);
  SAIL_THROW_UNLESS(f.good(), "cannot write '" << path << "'");
  f << "stream,delay_ms,controller,feed_forward,speed_factor,rms_pos_mm,max_pos_mm,rms_rot_deg,"
       "max_rot_deg,safe_stop_states,error\n";
  for (const SweepRow& r : rows)
    f << o.stream << "," << r.delay_ms << "," << r.controller << "," << FeedForward(r.controller)
      << "," << o.speed_factor << "," << 1e3 * r.stats.rms_pos_m() << "," << 1e3 * r.stats.max_pos_m
      << "," << r.stats.rms_rot_rad() * 180 / M_PI << "," << r.stats.max_rot_rad * 180 / M_PI << ","
      << r.stats.safe_stop_states << ",\"" << r.error << "\"\n";
}

void SavePlotOf(const std::vector<SweepRow>& rows, const SweepOptions& o, const std::string& path) {
  plot::LinePlot p;
  p.title = "circle tracking (r " + std::to_string(static_cast<int>(1000 * o.circle_radius_m)) +
            " mm) against injected " + o.stream + " delay";
  p.x_label = o.stream + " delay (ms)";
  p.y_label = "RMS position error (mm)";
  p.log_y = true;
  for (size_t k = 0; k < o.controllers.size(); ++k) {
    plot::Series s{o.controllers[k], {}, {}, plot::SeriesColor(static_cast<int>(k)), true};
    for (const SweepRow& r : rows)
      if (r.controller == o.controllers[k]) {
        s.x.push_back(r.delay_ms);
        s.y.push_back(r.error.empty() ? 1e3 * r.stats.rms_pos_m() : NAN);
      }
    p.series.push_back(s);
  }
  plot::SavePlot(p, path);
}

void RunSweep(const SweepOptions& o) {
  SAIL_THROW_UNLESS(o.stream == "command" || o.stream == "state" || o.stream == "gripper",
                    "--stream must be command, state or gripper, got '" << o.stream << "'");
  SAIL_THROW_UNLESS(!o.delays_ms.empty() && !o.controllers.empty(),
                    "--delays-ms and --controllers need at least one value");
  for (double d : o.delays_ms)
    SAIL_THROW_UNLESS(d >= 0 && std::isfinite(d), "--delays-ms: " << d << " is not a delay");
  std::filesystem::create_directories(o.out);
  // A domain of its own unless given, so a sweep does not talk to other servers.
  const int domain = o.domain >= 0 ? o.domain : 150 + static_cast<int>(::getpid() % 80);
  std::vector<SweepRow> rows;
  ProgressBar bar("sweep " + o.stream,
                  static_cast<long long>(o.delays_ms.size() * o.controllers.size()), 1);
  for (double d : o.delays_ms)
    for (const std::string& c : o.controllers) {
      rows.push_back(RunPoint(o, d, c, domain, o.out + "/server.log"));
      bar.Update(static_cast<long long>(rows.size()), c + " at " + std::to_string(d) + " ms");
    }
  bar.Finish();
  std::printf("%-10s %-10s %14s %14s %14s\n", "delay ms", "controller", "RMS pos mm", "max pos mm",
              "RMS rot deg");
  for (const SweepRow& r : rows) {
    if (!r.error.empty()) {
      std::printf("%-10.1f %-10s  did not finish: %s\n", r.delay_ms, r.controller.c_str(),
                  r.error.c_str());
      continue;
    }
    std::printf("%-10.1f %-10s %14.2f %14.2f %14.3f\n", r.delay_ms, r.controller.c_str(),
                1e3 * r.stats.rms_pos_m(), 1e3 * r.stats.max_pos_m,
                r.stats.rms_rot_rad() * 180 / M_PI);
  }
  WriteCsv(rows, o, o.out + "/sweep.csv");
  SavePlotOf(rows, o, o.out + "/sweep.png");
  std::printf("wrote %s/sweep.csv and %s/sweep.png\n", o.out.c_str(), o.out.c_str());
}

}  // namespace

void RegisterSweepCommand(CLI::App& app) {
  auto o = std::make_shared<SweepOptions>();
  CLI::App* c = app.add_subcommand(
      "sweep",
      "Latency sweep: for each delay and controller, a lockstep 'sail server' with that delay "
      "injected on one stream and a client tracking a circle over DDS; prints the tracking "
      "errors and writes sweep.csv and sweep.png (RMS error against delay).");
  c->add_option("--world", o->world, "world name or file")->capture_default_str();
  c->add_option("--stream", o->stream, "where the delay goes: command, state or gripper")
      ->capture_default_str();
  c->add_option("--delays-ms", o->delays_ms, "fixed delays of the grid")
      ->delimiter(',')
      ->capture_default_str();
  c->add_option("--jitter", o->jitter,
                "added to every delay, latency syntax (e.g. uniform_s=0.002,drop=0.01)");
  c->add_option("--controllers", o->controllers,
                "teleop (150/250, no feed-forward), high (300/400 + feed-forward), sim")
      ->delimiter(',')
      ->capture_default_str();
  c->add_option("--circle-radius-m", o->circle_radius_m, "circle radius")->capture_default_str();
  c->add_option("--circle-speed-m-s", o->circle_speed_m_s, "circle speed at speed factor 1")
      ->capture_default_str();
  c->add_option("--speed-factor", o->speed_factor, "c (< 1 is faster)")->capture_default_str();
  c->add_option("--domain", o->domain,
                "DDS domain of the sweep's servers (default: one of its own)");
  c->add_option("--out", o->out, "output directory")->capture_default_str();
  c->callback([o] { RunSweep(*o); });
}

}  // namespace sail::cli
