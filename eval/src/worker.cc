#include "worker.h"

#include <sched.h>
#include <unistd.h>
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <thread>

#include "sail/client/dds_episode.h"
#include "sail/common/check.h"
#include "sail/rollout/local_episode.h"

namespace sail::eval::detail {
namespace {

// How often a worker starts server and client afresh when it never hears
// from its live server.
constexpr int kConnectAttempts = 3;

int FirstDomain(const EvalConfig& c) {
  return c.first_domain >= 0 ? c.first_domain : 10 + static_cast<int>(::getpid() % 200);
}

// The first arm's executed chunks, for CON and WED.
std::vector<TimedChunk> Chunks(const client::PolicyRolloutResult& r) {
  std::vector<TimedChunk> out;
  for (const client::ChunkRecord& c : r.chunks) {
    TimedChunk t;
    t.times_s = c.times_s;
    t.positions_m = c.actions.leftCols(3);
    t.t_switch_s = c.t_arrive_s;
    out.push_back(std::move(t));
  }
  return out;
}

// Smoothness of the first arm's tool speed over the episode (left NaN
// without a profile to measure).
void Smoothness(const client::PolicyRolloutResult& r, double fs_hz, EpisodeRecord* e) {
  if (r.tool_positions_m.size() < 4) return;
  Eigen::MatrixXd p(static_cast<Eigen::Index>(r.tool_positions_m.size()), 3);
  for (size_t k = 0; k < r.tool_positions_m.size(); ++k)
    p.row(static_cast<Eigen::Index>(k)) = r.tool_positions_m[k].head<3>().transpose();
  const Eigen::VectorXd v = SpeedProfile(p, fs_hz);
  if (v.maxCoeff() <= 0) return;
  e->sparc = Sparc(v, fs_hz, {4, 20.0, 0.05});
  e->ldlj = Ldlj(v, fs_hz);
}

// The record of one finished episode.
EpisodeRecord MakeRecord(const Job& j, const client::PolicyRolloutResult& r, double t_max_s,
                         double control_dt_s) {
  EpisodeRecord e;
  e.task = j.task;
  e.method = j.method;
  e.scenario = j.scenario;
  e.trial = j.trial;
  e.success = r.success;
  e.time_s = r.time_s;
  e.t_max_s = t_max_s;
  e.guided_ratio = r.guided_ratio();
  e.exhaustions = r.schedule.exhaustions;
  const std::vector<TimedChunk> chunks = Chunks(r);
  e.con_m = Consistency(chunks);
  e.wed_m = WeightedEuclideanDistance(chunks);
  Smoothness(r, 1.0 / control_dt_s, &e);
  return e;
}

}  // namespace

std::string JobKey(const std::string& task, const std::string& method, int scenario, int trial) {
  return task + "|" + method + "|" + std::to_string(scenario) + "|" + std::to_string(trial);
}

client::PolicyRolloutOptions OptionsFor(const EvalConfig& c, const client::MethodSpec& m,
                                        int trial) {
  client::PolicyRolloutOptions o;
  o.method = m;
  o.inference_delay_s = c.protocol.delay_actions > 0 ? 0.0 : c.delay_s;
  o.delay_actions = c.protocol.delay_actions;
  o.record = true;
  o.trial = static_cast<uint64_t>(trial);
  return o;
}

Worker::Worker(EvalConfig c, int index) : c_(std::move(c)), index_(index) {
  if (c_.transport == Transport::kDds) StartServer();
}

EpisodeRecord Worker::Run(const Job& j) {
  const client::MethodSpec m = MethodFor(c_.protocol, c_.guidance, j.task, j.method, c_.speed);
  policy::Policy* pi = PolicyFor(j.task, client::CheckpointKind(m));
  client::PolicyRolloutOptions o = OptionsFor(c_, m, j.trial);
  if (m.bid.samples >= 2) o.bid_weak = PolicyFor(j.task, WeakSource(m));
  for (int attempt = 1;; ++attempt) {
    client::RobotEpisode* ep = EpisodeFor(j.task);
    try {
      const client::PolicyRolloutResult r =
          client::RunPolicyEpisode(ep, pi, c_.first_seed + static_cast<uint64_t>(j.scenario), o);
      return MakeRecord(j, r, specs_.at(j.task).t_max_s, ep->control_dt_s());
    } catch (const Error& e) {
      if (server_ && !server_->running())
        SAIL_THROW("eval worker " << index_ << ": the server stopped (log " << server_->log_path()
                                  << "):\n"
                                  << server_->log());
      // A live server this client never heard from: start both afresh
      // (seen rarely under ASan: one worker's client receives nothing).
      const auto* dds = dynamic_cast<const client::DdsEpisode*>(ep);
      if (!dds || dds->connected() || attempt >= kConnectAttempts) throw;
      std::fprintf(stderr, "eval worker %d: %s; restarting its server and client (attempt %d)\n",
                   index_, e.what(), attempt + 1);
      Restart();
    }
  }
}

int UsableCpus() {
  cpu_set_t set;
  CPU_ZERO(&set);
  if (sched_getaffinity(0, sizeof set, &set) == 0 && CPU_COUNT(&set) > 0) return CPU_COUNT(&set);
  return static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
}

int ServerSpinWaitUs(const EvalConfig& c) {
  if (c.server_spin_wait_us >= 0) return c.server_spin_wait_us;
  return 2 * std::max(1, c.workers) > UsableCpus() ? 0 : -1;
}

// Ends this worker's server and its client side, then starts them anew.
void Worker::Restart() {
  episodes_.clear();
  participant_.reset();
  server_.reset();
  ++restarts_;
  StartServer();
}

// A lockstep server hosting every task's world, object poses at the
// control rate, a watchdog that never fires on a slow inference.
void Worker::StartServer() {
  const int domain = FirstDomain(c_) + index_;
  const RobotKeys keys = RobotKeysOf(c_.robot_security_dir, domain);
  std::vector<std::string> argv = {
      c_.server_executable.empty() ? SelfExecutable() : c_.server_executable,
      "server",
      "--clock",
      "lockstep",
      "--domain",
      std::to_string(domain),
      "--command-timeout-s",
      "60"};
  double rate_hz = 0.0;
  for (const std::string& t : c_.tasks) {
    const worlds::WorldSpec& spec = Spec(t);
    argv.insert(argv.end(), {"--world", spec.file.empty() ? t : spec.file});
    rate_hz = std::max(rate_hz, 1.0 / (spec.physics.dt_s * spec.physics.control_period_ticks));
  }
  argv.insert(argv.end(), {"--object-rate-hz", std::to_string(rate_hz)});
  if (!keys.server.empty()) argv.insert(argv.end(), {"--security", keys.server});
  if (c_.shared_memory) argv.push_back("--shm");
  if (const int spin_us = ServerSpinWaitUs(c_); spin_us >= 0)
    argv.insert(argv.end(), {"--spin-wait-us", std::to_string(spin_us)});
  const std::string dir = c_.log_dir.empty()
                              ? std::filesystem::path(c_.results_path).parent_path().string()
                              : c_.log_dir;
  const std::string log = (dir.empty() ? std::string(".") : dir) + "/server_" +
                          std::to_string(index_) +
                          (restarts_ ? "_restart" + std::to_string(restarts_) : "") + ".log";
  server_ = std::make_unique<ChildProcess>(argv, log);
  SAIL_THROW_UNLESS(server_->started(), "eval: cannot start " << argv[0]);
  protocol::DdsConfig dds;
  dds.domain_id = domain;
  dds.security_dir = keys.commander;
  dds.shared_memory = c_.shared_memory;
  participant_ = std::make_unique<protocol::Participant>(dds);
}

const worlds::WorldSpec& Worker::Spec(const std::string& task) {
  auto it = specs_.find(task);
  if (it == specs_.end()) it = specs_.emplace(task, worlds::LoadWorldSpec(task)).first;
  return it->second;
}

client::RobotEpisode* Worker::EpisodeFor(const std::string& task) {
  auto& ep = episodes_[task];
  if (ep) return ep.get();
  if (server_) {
    // The server this worker started may be slow to come up (a loaded
    // machine, sanitizers): wait for it as long as it lives.
    client::DdsEpisodeConfig dc;
    dc.connect_timeout_s = c_.connect_timeout_s;
    dc.server_alive = [this] { return server_->running(); };
    ep = std::make_unique<client::DdsEpisode>(*participant_, Spec(task), controller::TeleopGains(),
                                              dc);
  } else
    ep = std::make_unique<rollout::LocalEpisode>(Spec(task), controller::TeleopGains());
  return ep.get();
}

policy::Policy* Worker::PolicyFor(const std::string& task, const std::string& source) {
  auto& pi = policies_[CheckpointName(task, source)];
  if (!pi) pi = policy::LoadPolicy(CheckpointFor(c_, task, source));
  return pi.get();
}

}  // namespace sail::eval::detail
