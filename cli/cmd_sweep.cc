// `sail sweep`: how tracking and task success degrade with injected latency.
// Robot streams (command, state, gripper): for every delay of a grid and
// every controller, a lockstep `sail server` child process with that delay on
// the stream, and a client driving the robot around a circle over DDS; one
// CSV row per run and a plot of RMS error against delay. The inference
// stream: the evaluation runner per delay (methods on a task's shipped
// checkpoints), success rate against delay.
#include <unistd.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <utility>

#include "cli/client_run.h"
#include "cli/commands.h"
#include "cli/enum_option.h"
#include "sail/common/check.h"
#include "sail/common/child_process.h"
#include "sail/common/progress.h"
#include "sail/eval/runner.h"
#include "sail/plot/line_plot.h"
#include "sail/protocol/dds.h"

namespace sail::cli {

// Where a sweep's delay goes: a server stream (tracking a circle) or the
// policy's inference (task success).
enum class SweepStream { kCommand, kState, kGripper, kInference };

}  // namespace sail::cli

namespace sail {
template <>
struct EnumNames<cli::SweepStream> {
  static constexpr const char* kWhat = "--stream";
  static constexpr std::array<std::pair<cli::SweepStream, const char*>, 4> kNames = {
      {{cli::SweepStream::kCommand, "command"},
       {cli::SweepStream::kState, "state"},
       {cli::SweepStream::kGripper, "gripper"},
       {cli::SweepStream::kInference, "inference"}}};
};
}  // namespace sail

namespace sail::cli {
namespace {

struct SweepOptions {
  std::string world = "franka_table";
  SweepStream stream = SweepStream::kCommand;
  std::vector<double> delays_ms = {0, 5, 10, 20};
  std::vector<std::string> controllers = {"teleop", "high"};
  std::string jitter;  // added to every fixed delay, latency syntax
  double circle_radius_m = 0.1, circle_speed_m_s = 0.5, speed_factor = 1.0;
  int domain = -1;
  bool shm = false;  // also $SAIL_DDS_SHM=1
  // DDS Security for the servers and clients the sweep starts: a directory
  // with the 'server' and 'commander' bundles of one robot CA (as sail eval's).
  std::string robot_security;
  std::string out = "out/sweep";
  // --stream inference: policies on a task.
  std::string task = "lift";
  std::vector<std::string> methods = {"dp_fast", "sail"};
  int seeds = 5;
  double speed = 0.5;
  std::string policies = "policy/checkpoints";
  eval::Transport transport = eval::Transport::kDds;
  int workers = 2;
};

struct SweepRow {
  double delay_ms = 0.0;
  std::string controller;
  client::TrackingStats stats;
  std::string error;  // why the run did not finish, if it did not
};

// "teleop" tracks poses only (as teleoperation does); the others use the
// spline's twist as feed-forward.
bool FeedForward(const std::string& gains) {
  return controller::GainsSetting::Parse(gains).high_gain();
}

SweepRow RunPoint(const SweepOptions& o, double delay_ms, const std::string& controller, int domain,
                  const eval::RobotKeys& keys, const std::string& log_path) {
  SweepRow row{delay_ms, controller, {}, ""};
  std::ostringstream spec;
  spec << "fixed_s=" << delay_ms / 1000.0;
  if (!o.jitter.empty()) spec << "," << o.jitter;
  std::vector<std::string> argv = {SelfExecutable(),
                                   "server",
                                   "--clock",
                                   "lockstep",
                                   "--world",
                                   o.world,
                                   "--domain",
                                   std::to_string(domain),
                                   "--command-timeout-s",
                                   "30",
                                   "--" + std::string(EnumName(o.stream)) + "-latency",
                                   spec.str()};
  if (o.shm) argv.push_back("--shm");
  if (!keys.server.empty()) argv.insert(argv.end(), {"--security", keys.server});
  ChildProcess server(argv, log_path);
  SAIL_THROW_UNLESS(server.started(), "sweep: cannot start 'sail server' (log " << log_path << ")");
  ClientOptions c;
  c.world = o.world;
  c.dds.domain = domain;
  c.dds.shm = o.shm;
  c.dds.security_dir = keys.commander;
  c.controller = controller;
  c.no_feed_forward = !FeedForward(controller);
  c.circle_radius_m = o.circle_radius_m;
  c.circle_speed_m_s = o.circle_speed_m_s;
  c.speed_factor = o.speed_factor;
  c.connect_timeout_s = 120.0;  // a loaded machine may start the server slowly
  c.server_alive = [&server] { return server.running(); };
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
       "max_rot_deg,error\n";
  for (const SweepRow& r : rows)
    f << EnumName(o.stream) << "," << r.delay_ms << "," << r.controller << ","
      << FeedForward(r.controller) << "," << o.speed_factor << "," << 1e3 * r.stats.rms_pos_m()
      << "," << 1e3 * r.stats.max_pos_m << "," << r.stats.rms_rot_rad() * 180 / M_PI << ","
      << r.stats.max_rot_rad * 180 / M_PI << ","
      << "\"" << r.error << "\"\n";
}

// One line per name (controller or method) against delay: y_of(row) of the
// rows whose name_of(row) it is.
template <typename Row, typename NameOf, typename YOf>
void SaveLinesByName(plot::LinePlot p, const std::vector<std::string>& names,
                     const std::vector<Row>& rows, NameOf name_of, YOf y_of,
                     const std::string& path) {
  for (size_t k = 0; k < names.size(); ++k) {
    plot::Series s{names[k], {}, {}, plot::SeriesColor(static_cast<int>(k)), true};
    for (const Row& r : rows)
      if (name_of(r) == names[k]) {
        s.x.push_back(r.delay_ms);
        s.y.push_back(y_of(r));
      }
    p.series.push_back(s);
  }
  plot::SavePlot(p, path);
}

void SavePlotOf(const std::vector<SweepRow>& rows, const SweepOptions& o, const std::string& path) {
  plot::LinePlot p;
  p.title = "circle tracking (r " + std::to_string(static_cast<int>(1000 * o.circle_radius_m)) +
            " mm) against injected " + EnumName(o.stream) + " delay";
  p.x_label = std::string(EnumName(o.stream)) + " delay (ms)";
  p.y_label = "RMS position error (mm)";
  p.log_y = true;
  SaveLinesByName(
      p, o.controllers, rows, [](const SweepRow& r) { return r.controller; },
      [](const SweepRow& r) { return r.error.empty() ? 1e3 * r.stats.rms_pos_m() : NAN; }, path);
}

// Task success against the modelled inference delay: one evaluation per
// delay (results kept per delay, so a rerun resumes), SR and time per method.
void RunInferenceSweep(const SweepOptions& o) {
  std::filesystem::create_directories(o.out);
  struct Row {
    double delay_ms;
    std::string method;
    eval::Summary s;
  };
  std::vector<Row> rows;
  eval::EvalConfig c;
  c.tasks = {o.task};
  c.methods = o.methods;
  c.scenarios = o.seeds;
  c.speed = o.speed;
  c.policies_dir = o.policies;
  c.transport = o.transport;
  c.shared_memory = o.shm && o.transport == eval::Transport::kDds;
  SAIL_THROW_UNLESS(o.robot_security.empty() || o.transport == eval::Transport::kDds,
                    "--robot-security secures server/client pairs: it needs --transport dds, "
                    "not process");
  c.robot_security_dir = o.robot_security;
  c.workers = o.workers;
  if (o.domain >= 0) c.first_domain = o.domain;
  // Every delay is checked before any episode runs: a refused point (a
  // guided method whose delay outruns its conditioning) fails the sweep at
  // once, not after the points before it.
  for (double d : o.delays_ms) {
    c.delay_s = d / 1000.0;
    eval::CheckEvaluation(c);
  }
  // Timed once and remembered, as `sail eval` does, so a rerun skips it.
  const double demo_length_s = eval::DemoLengths(c, o.out + "/demo_lengths.json").at(o.task);
  for (double d : o.delays_ms) {
    c.delay_s = d / 1000.0;
    std::ostringstream name;
    name << o.out << "/inference_" << d << "ms.jsonl";
    c.results_path = name.str();
    const int total = static_cast<int>(o.methods.size()) * o.seeds;
    ProgressBar bar("sweep inference " + std::to_string(static_cast<int>(d)) + " ms", total, 1);
    const std::vector<eval::EpisodeRecord> records =
        eval::RunEvaluation(c, [&](const eval::EvalProgress& p) { bar.Update(p.done); });
    bar.Finish();
    for (const std::string& m : o.methods) {
      std::vector<eval::EpisodeRecord> mine;
      for (const auto& r : records)
        if (r.method == m) mine.push_back(r);
      rows.push_back({d, m, eval::Summarize(mine, demo_length_s)});
    }
  }
  std::printf("%s, c %.2f, %d seeds per point:\n%-10s %-10s %8s %10s %8s %12s\n", o.task.c_str(),
              o.speed, o.seeds, "delay ms", "method", "SR", "ATR s", "guided", "exhaustions");
  std::ofstream f(o.out + "/sweep.csv");
  SAIL_THROW_UNLESS(f.good(), "cannot write '" << o.out << "/sweep.csv'");
  f << "stream,delay_ms,task,method,speed,episodes,successes,sr,sr_low,sr_high,atr_s,tpr,"
       "guided_ratio,exhaustions\n";
  for (const Row& r : rows) {
    std::printf("%-10.1f %-10s %4d/%-3d %10.2f %7.0f%% %12.1f\n", r.delay_ms, r.method.c_str(),
                r.s.successes, r.s.episodes, r.s.atr_s, 100 * r.s.guided_ratio, r.s.exhaustions);
    f << "inference," << r.delay_ms << "," << o.task << "," << r.method << "," << o.speed << ","
      << r.s.episodes << "," << r.s.successes << "," << r.s.sr.value << "," << r.s.sr.low << ","
      << r.s.sr.high << "," << r.s.atr_s << "," << r.s.tpr.value << "," << r.s.guided_ratio << ","
      << r.s.exhaustions << "\n";
  }
  plot::LinePlot p;
  p.title = o.task + ": success rate against inference delay (c " +
            std::to_string(o.speed).substr(0, 4) + ")";
  p.x_label = "modelled inference delay (ms)";
  p.y_label = "success rate";
  p.y_min = 0.0;
  p.y_max = 1.0;
  SaveLinesByName(
      p, o.methods, rows, [](const Row& r) { return r.method; },
      [](const Row& r) { return r.s.sr.value; }, o.out + "/sweep.png");
  std::printf("wrote %s/sweep.csv and %s/sweep.png\n", o.out.c_str(), o.out.c_str());
}

void RunSweep(const SweepOptions& o) {
  SAIL_THROW_UNLESS(!o.delays_ms.empty(), "--delays-ms needs at least one value");
  SAIL_THROW_UNLESS(!o.shm || o.robot_security.empty(),
                    "--shm (or SAIL_DDS_SHM=1) and --robot-security do not go together: iceoryx "
                    "hands samples to every process on the host, past DDS Security");
  for (double d : o.delays_ms)
    SAIL_THROW_UNLESS(d >= 0 && std::isfinite(d), "--delays-ms: " << d << " is not a delay");
  if (o.stream == SweepStream::kInference) {
    RunInferenceSweep(o);
    return;
  }
  SAIL_THROW_UNLESS(!o.controllers.empty(), "--controllers needs at least one value");
  std::filesystem::create_directories(o.out);
  // A domain of its own unless given, so a sweep does not talk to other servers.
  const int domain = o.domain >= 0 ? o.domain : 150 + static_cast<int>(::getpid() % 80);
  const eval::RobotKeys keys = eval::RobotKeysOf(o.robot_security, domain);
  std::vector<SweepRow> rows;
  ProgressBar bar("sweep " + std::string(EnumName(o.stream)),
                  static_cast<long long>(o.delays_ms.size() * o.controllers.size()), 1);
  for (double d : o.delays_ms)
    for (const std::string& c : o.controllers) {
      rows.push_back(RunPoint(o, d, c, domain, keys, o.out + "/server.log"));
      std::ostringstream at;
      at << c << " at " << d << " ms";
      bar.Update(static_cast<long long>(rows.size()), at.str());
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
  AddEnumOption(c, "--stream", &o->stream,
                "where the delay goes: a server stream (the client tracks a circle) or the "
                "policy's inference (task success of --methods on --task)");
  c->add_option("--task", o->task, "inference: the task")->capture_default_str();
  c->add_option("--methods", o->methods, "inference: methods (sail docs)")
      ->delimiter(',')
      ->capture_default_str();
  c->add_option("--seeds", o->seeds, "inference: episodes per method and delay")
      ->capture_default_str();
  c->add_option("--speed", o->speed, "inference: c of dp_fast and SAIL's c_fast")
      ->capture_default_str();
  c->add_option("--policies", o->policies, "inference: checkpoint root (<task>_<source>/)")
      ->capture_default_str();
  AddEnumOption(c, "--transport", &o->transport, "inference: dds (server/client pairs) or process");
  c->add_option("--workers", o->workers, "inference: episodes in parallel")->capture_default_str();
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
  c->add_flag("--shm", o->shm,
              "servers and clients exchange samples through iceoryx shared memory when a RouDi "
              "runs (scripts/shm.sh start), else UDP, said once (default: $SAIL_DDS_SHM=1)");
  c->add_option("--robot-security", o->robot_security,
                "DDS Security on the robot command path of the servers and clients the sweep "
                "starts: a directory with the 'server' and 'commander' bundles of one robot CA "
                "(scripts/make-robot-keys.sh <dir> server:server commander:commander; not with "
                "--shm; default: open domains)");
  c->add_option("--out", o->out, "output directory")->capture_default_str();
  c->callback([o] {
    o->shm = o->shm || protocol::SharedMemoryFromEnvironment();
    RunSweep(*o);
  });
}

}  // namespace sail::cli
