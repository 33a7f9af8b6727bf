// `sail monitor`: watch a served world's measured latency per stream while
// a rehearsal runs: the server's view (EpisodeStatus.streams) and every
// client's (ClientHealth), as a table, once or every period.
#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <map>
#include <thread>

#include "cli/commands.h"
#include "cli/dds_options.h"
#include "cli/stream_table.h"
#include "sail/common/check.h"
#include "sail/protocol/dds.h"
#include "sail/protocol/topics.h"

namespace sail::cli {
namespace {

struct MonitorOptions {
  std::string world = "franka_table";
  DdsOptions dds;
  double period_s = 1.0;
  double duration_s = 0.0;
  double wait_s = 10.0;
  bool once = false;
};

volatile std::sig_atomic_t g_stop = 0;
void OnSignal(int) { g_stop = 1; }

void PrintReport(const protocol::EpisodeStatusMsg& status,
                 const std::map<std::string, protocol::ClientHealthMsg>& clients) {
  std::printf("%s: episode %u %s, t = %.3f s (tick %lld)\n", status.world.c_str(), status.episode,
              protocol::ToString(status.state), status.time_s, static_cast<long long>(status.tick));
  PrintStreamHeader(stdout);
  PrintStreams(stdout, "server", status.streams);
  for (const auto& [name, h] : clients)
    if (h.episode == status.episode) PrintStreams(stdout, name, h.streams);
  std::fflush(stdout);
}

void Run(const MonitorOptions& o) {
  SAIL_THROW_UNLESS(o.period_s > 0, "--period-s must be positive");
  const protocol::DdsConfig dds = MakeDdsConfig(o.dds);
  protocol::Participant participant(dds);
  protocol::Subscriber<protocol::EpisodeStatusMsg> status_sub(
      participant, protocol::topics::EpisodeStatus(o.world), protocol::Qos::kLatched);
  protocol::Subscriber<protocol::ClientHealthMsg> health_sub(
      participant, protocol::topics::ClientHealth(o.world), protocol::Qos::kLatchedPerWriter);
  std::vector<protocol::EpisodeStatusMsg> statuses;
  std::vector<protocol::ClientHealthMsg> reports;
  protocol::EpisodeStatusMsg status;
  std::map<std::string, protocol::ClientHealthMsg> clients;

  // The server must be there.
  SAIL_THROW_UNLESS(status_sub.Wait(o.wait_s), "no status from world '"
                                                   << o.world << "' within " << o.wait_s
                                                   << " s: is 'sail server' serving it on domain "
                                                   << dds.domain_id << "?");
  // Clients' reports follow once they are discovered.
  health_sub.Wait(std::min(o.wait_s, 1.0));
  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);
  const auto start = std::chrono::steady_clock::now();
  for (;;) {
    // Everything that arrived: the newest status, each client's newest report.
    statuses.clear();
    if (status_sub.Take(&statuses) > 0) status = statuses.back();
    reports.clear();
    health_sub.Take(&reports);
    for (auto& r : reports) clients[r.client] = std::move(r);
    PrintReport(status, clients);
    const double elapsed_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (o.once || g_stop || (o.duration_s > 0 && elapsed_s >= o.duration_s)) break;
    std::this_thread::sleep_for(std::chrono::duration<double>(o.period_s));
    if (g_stop) break;
  }
}

}  // namespace

void RegisterMonitorCommand(CLI::App& app) {
  auto o = std::make_shared<MonitorOptions>();
  CLI::App* cmd = app.add_subcommand(
      "monitor",
      "Print a served world's measured latency per stream, as the server and each client "
      "report it (EpisodeStatus and ClientHealth topics)");
  cmd->add_option("--world", o->world, "World name (as served)")->capture_default_str();
  AddDdsOptions(cmd, &o->dds, "observer");
  cmd->add_option("--period-s", o->period_s, "Seconds between reports")->capture_default_str();
  cmd->add_option("--duration-s", o->duration_s, "Stop after this long (0: until Ctrl-C)")
      ->capture_default_str();
  cmd->add_option("--wait-s", o->wait_s, "How long to wait for the server")->capture_default_str();
  cmd->add_flag("--once", o->once, "Print one report and exit");
  cmd->callback([o] { Run(*o); });
}

}  // namespace sail::cli
