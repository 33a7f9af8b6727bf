// An evaluation worker (inside sail_eval): the episodes of one server/client
// pair over DDS, or of a world stepped in the worker's own thread. Used by
// the runner's local workers and by `sail worker` (remote.cc).
#pragma once

#include <map>
#include <memory>
#include <string>

#include "sail/client/policy_runtime.h"
#include "sail/client/robot_episode.h"
#include "sail/common/child_process.h"
#include "sail/eval/metrics.h"
#include "sail/eval/runner.h"
#include "sail/policy/policy.h"
#include "sail/protocol/dds.h"
#include "sail/worlds/world_spec.h"

namespace sail::eval::detail {

// One episode of the grid.
struct Job {
  std::string task, method;
  int scenario = 0, trial = 0;
};
std::string JobKey(const std::string& task, const std::string& method, int scenario, int trial);
// The key of anything that names one episode (Job, EpisodeId, EpisodeRecord).
template <typename Episode>
std::string KeyOf(const Episode& e) {
  return JobKey(e.task, e.method, e.scenario, e.trial);
}

// The CPUs this process may run on (its affinity mask: a Slurm allocation's
// or a container's cpuset, not the whole machine's).
int UsableCpus();
// How long each local server polls for a lockstep tick's commands, in
// microseconds (`sail server --spin-wait-us`): the configured time, else 0
// when the local server/client pairs outnumber the pairs of usable CPUs
// (every CPU is busy and a poll takes the time another pair needs;
// docs/performance.md), else -1 (the server's default).
int ServerSpinWaitUs(const EvalConfig& c);

// Rollout options of `method` for `trial` under the evaluation's settings.
client::PolicyRolloutOptions OptionsFor(const EvalConfig& c, const client::MethodSpec& m,
                                        int trial);

// Runs jobs of the evaluation `c` (tasks, speed, delay, seeds, checkpoints,
// transport). With transport "dds" it starts a lockstep `sail server`
// hosting every task's world on domain first_domain + index (its log in
// log_dir, else beside results_path) and drives it over DDS; a server it
// never hears from is started afresh, at most three times in all.
class Worker {
 public:
  Worker(EvalConfig c, int index);
  // Throws sail::Error for a missing checkpoint, a server that stopped or
  // never answered.
  EpisodeRecord Run(const Job& j);

 private:
  void Restart();
  void StartServer();
  const worlds::WorldSpec& Spec(const std::string& task);
  client::RobotEpisode* EpisodeFor(const std::string& task);
  policy::Policy* PolicyFor(const std::string& task, const std::string& source);

  EvalConfig c_;
  int index_;
  std::unique_ptr<ChildProcess> server_;
  std::unique_ptr<protocol::Participant> participant_;
  int restarts_ = 0;
  std::map<std::string, worlds::WorldSpec> specs_;
  std::map<std::string, std::unique_ptr<client::RobotEpisode>> episodes_;
  std::map<std::string, std::unique_ptr<policy::Policy>> policies_;
};

}  // namespace sail::eval::detail
