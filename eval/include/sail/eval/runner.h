// The evaluation runner: every (task, method, scenario, trial) episode in
// lockstep, one result record per episode appended to a JSON lines file as
// it finishes. A rerun with the same file skips the episodes already
// recorded, so an interrupted evaluation resumes where it stopped and never
// loses finished episodes.
//
// Episodes run on workers. With transport "dds" a worker is a server/client
// pair: a `sail server` child process (lockstep, every task's world, a DDS
// domain of its own) and the policy runtime in a thread of this process
// driving it over the topic contract (client::DdsEpisode). With "process"
// a worker steps the world in its own thread (rollout::LocalEpisode). Both
// give the same episodes (tests/integration/policy_dds_test.cc). With
// `remote`, workers on other hosts (`sail worker`, sail/eval/remote.h) found
// over DDS take episodes too, as many as they are, beside the local ones.
#pragma once

#include <functional>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "sail/client/method.h"
#include "sail/eval/metrics.h"
#include "sail/eval/protocol.h"
#include "sail/eval/remote.h"

namespace sail::eval {

// One episode of an evaluation's grid.
struct EpisodeId {
  std::string task, method;
  int scenario = 0, trial = 0;  // scenario k has world seed first_seed + k
  bool operator==(const EpisodeId& o) const {
    return task == o.task && method == o.method && scenario == o.scenario && trial == o.trial;
  }
};

// How a worker reaches its world: kDds, a lockstep `sail server` child and
// the client over DDS; kProcess, the world stepped in the worker's thread.
enum class Transport { kDds, kProcess };

struct EvalConfig {
  std::vector<std::string> tasks{"stacking_cups"};
  std::vector<std::string> methods{"dp_fast", "sail"};
  int scenarios = 5;  // world seeds first_seed, first_seed + 1, ...
  int trials = 1;     // policy-noise seeds per scenario
  // Empty: every episode of the grid above; else only these of it (a Slurm
  // array task's shard, sail/eval/slurm.h).
  std::vector<EpisodeId> episodes;
  uint64_t first_seed = 1000;
  double speed = 0.5;    // c of dp_fast, c_fast of SAIL (a protocol may set it per task)
  double delay_s = 0.1;  // modelled sensing-to-action delay (sim time; unused when the
                         // protocol gives the delay in actions)
  // How every method runs per task (protocol.h; default fixed-delay), and
  // overrides of the guided methods' guidance.
  EvalProtocol protocol;
  GuidanceOverride guidance;
  // Checkpoints: <policies_dir>/<task>_<action source>/ (policy.json + model.pt).
  std::string policies_dir = "policy/checkpoints";
  std::string results_path = "eval_results.jsonl";
  int demo_length_samples = 3;  // scripted demos timed for SOD
  Transport transport = Transport::kDds;
  int workers = 1;                // episodes in parallel (one per core)
  int first_domain = -1;          // DDS domain of worker 0 (+1 per worker); < 0: from the pid
  std::string server_executable;  // `sail` to start servers with; empty: this executable
  std::string log_dir;            // server logs; empty: next to results_path
  // DDS Security on the robot command path of the local server/client
  // pairs (--transport dds): a directory holding the bundles 'server' and
  // 'commander' of one robot CA (scripts/make-robot-keys.sh <dir>
  // server:server commander:commander); each server runs with <dir>/server
  // and its client with <dir>/commander. Empty: open domains. Needs every
  // worker's domain <= protocol::kMaxSecuredDomainId. Changes no record.
  std::string robot_security_dir;
  // The local server/client pairs (--transport dds) exchange samples
  // through iceoryx shared memory when a RouDi runs (scripts/shm.sh start),
  // else over UDP, said once. Changes no record.
  bool shared_memory = false;
  // How long each local server polls for a lockstep tick's commands before
  // it sleeps (`sail server --spin-wait-us`); < 0: 0 when the local pairs
  // outnumber the pairs of the CPUs this process may use, else the server's
  // default (detail::ServerSpinWaitUs). Changes no record.
  int server_spin_wait_us = -1;
  // How long a worker waits for the server it started (while it lives)
  // before it starts server and client afresh (3 attempts in all).
  double connect_timeout_s = 60.0;
  // Remote workers: hand episodes to every `sail worker` announcing itself
  // on eval_domain (workers may then be 0: all episodes run remotely). One
  // unheard for worker_timeout_s is lost and its episode runs again elsewhere.
  bool remote = false;
  int eval_domain = kDefaultEvalDomain;
  std::string eval_dds_config;  // Cyclone XML of that channel; empty: $SAIL_DDS_CONFIG or loopback
  // DDS Security keys of that channel (scripts/make-eval-keys.sh): only
  // workers with keys from the same CA are heard; empty: an open channel.
  std::string eval_security_dir;
  double worker_timeout_s = 10.0;
};

// A checkpoint's name, "<task>_<kind>" with the kind a method runs
// (client::CheckpointKind: lift_commanded, lift_act_reached): its directory
// under the policies root and its key in the settings file.
std::string CheckpointName(const std::string& task, const std::string& kind);
// Where a method's policy for a task lives; throws sail::Error naming the
// directory when it does not exist.
std::string CheckpointFor(const EvalConfig& config, const std::string& task,
                          const std::string& kind);
// BID's weaker policy (forward contrast) is an early checkpoint of the same
// training, found as the action source "<source>_weak" (e.g. lift_commanded_weak).
std::string WeakSource(const client::MethodSpec& method);
// The action sources of the checkpoints `method` needs (BID also its weak one).
std::vector<std::string> CheckpointSources(const std::string& method, double speed);

std::string ToJsonLine(const EpisodeRecord& record);
// The record of one results line; throws sail::Error for anything else.
EpisodeRecord FromJsonLine(const std::string& line);
// Reads a results file; text after the last newline (an interrupted write)
// is ignored, any malformed complete line is an error naming the line.
std::vector<EpisodeRecord> LoadResults(const std::string& path);
// LoadResults for a file that records will be appended to: an interrupted
// last line is cut off the file (that episode runs again), so the next
// record starts on a line of its own.
std::vector<EpisodeRecord> LoadResultsForAppending(const std::string& path);

// What a results file's records depend on besides their own fields: speed,
// delay, protocol and guidance overrides, first seed and the digest
// (remote.h) of every checkpoint the configured (task, method) pairs use,
// as JSON. Written beside the results
// (SettingsPathFor) by RunEvaluation.
nlohmann::json ResultSettings(const EvalConfig& config);
// <results without extension>.settings.json
std::string SettingsPathFor(const std::string& results_path);
// A rerun into the same results file must share the earlier runs' settings,
// or its tables would mix two evaluations: throws sail::Error naming `path`
// and the first setting (or checkpoint) where `now` differs from `recorded`;
// checkpoints only one of them names are not compared (a rerun may add
// methods or tasks). Returns `recorded` with `now`'s further checkpoints.
nlohmann::json MergeResultSettings(const nlohmann::json& recorded, const nlohmann::json& now,
                                   const std::string& path);

// The settings to record beside config.results_path before an episode
// runs: `now` (ResultSettings), merged with those already recorded there
// (MergeResultSettings, which throws when they differ). WriteSettings
// writes them to SettingsPathFor(config.results_path).
nlohmann::json CheckedSettings(const EvalConfig& config, const nlohmann::json& now);
void WriteSettings(const EvalConfig& config, const nlohmann::json& settings);

// Refuses an evaluation that cannot run as configured, before any episode:
// unknown methods, tasks the protocol requires but lacks, missing
// checkpoints, and a guided method whose delay spans more than its
// policy's H_c intervals (rollout::CheckRolloutOptions). Throws sail::Error
// naming the task and method.
void CheckEvaluation(const EvalConfig& config);

struct EvalProgress {
  int done = 0, total = 0;
  const EpisodeRecord* last = nullptr;  // null for skipped (already recorded) episodes
  int filmed = 0, to_film = 0;          // videos, after the episodes
};

// Runs what is missing from config.results_path on config.workers workers,
// after checking the settings of the records already there
// (MergeResultSettings; a results file without a settings file, written
// before settings were recorded, is taken as it is).
// `video_dir`, when set, gets one MP4 per (task, method) (VideoName): its
// first scenario and trial, filmed from an in-process run of the same
// episode (the world's first camera, 20 frames per second of sim time), and
// a film strip of it (FilmStripName). Returns
// every record of the configured grid (old and new). Throws sail::Error for
// a server that does not come up, a missing
// checkpoint, or settings that differ from the recorded ones; records written before the error stay
// in the file.
// The files RunEvaluation films (task, method) into, inside `video_dir`:
// "<task>_<method>.mp4" and its film strip "<task>_<method>.jpg".
std::string VideoName(const std::string& task, const std::string& method);
std::string FilmStripName(const std::string& task, const std::string& method);
std::vector<EpisodeRecord> RunEvaluation(const EvalConfig& config,
                                         const std::function<void(const EvalProgress&)>& progress,
                                         const std::string& video_dir = "");

// The key bundles of a secured server/client pair in `dir`
// (EvalConfig::robot_security_dir, `sail sweep --robot-security`): its
// 'server' and 'commander' bundles, both empty for an empty `dir`. Throws
// sail::Error naming a missing bundle and the command that makes both, or a
// `domain` above what DDS Security's access control accepts.
struct RobotKeys {
  std::string server, commander;
};
RobotKeys RobotKeysOf(const std::string& dir, int domain);

// Mean duration of scripted demonstrations of `task` (seeds 0..n-1), for SOD.
double MeanDemoLength(const std::string& task, int n);
// MeanDemoLength of every configured task with config.demo_length_samples
// demos, remembered in `cache_path` (JSON) so reruns do not repeat them.
std::map<std::string, double> DemoLengths(const EvalConfig& config, const std::string& cache_path);

// Table 1 layout: rows = methods, columns = tasks x {SR, TPR, ATR, SOD};
// the smoothness table (SR, SPARC, CON, WED, guided ratio, exhaustions); and
// the ablation table in the paper's appendix layout (per task rows SR, TPR,
// ATR, SOD; columns DP, SAIL, -HG, -AS, -C, Commanded poses, those
// configured), empty unless sail and at least one ablation are configured.
struct Tables {
  std::string table1_md, table1_csv, smoothness_md, ablation_md;
};
Tables MakeTables(const std::vector<EpisodeRecord>& records, const EvalConfig& config,
                  const std::map<std::string, double>& demo_length_s);
// Summarize of (task, method)'s records (episodes == 0 when there are none),
// SOD from demo_length_s[task] when known.
Summary SummaryOf(const std::vector<EpisodeRecord>& records, const std::string& task,
                  const std::string& method, const std::map<std::string, double>& demo_length_s);

// Whether a method's settings change with the speed factor c (dp_fast,
// bid_fast, SAIL and its ablations do; dp, awe, aggregated_actions run at
// c = 1 whatever c is). Throws sail::Error for an unknown method.
bool DependsOnSpeed(const std::string& method);

// An evaluation repeated per value of one setting: the speed factor c (a
// method that does not depend on c is run once and repeated at every speed)
// or the modelled sensing-to-action delay in ms (every method at every
// delay). summaries[task][method][k] is the method's summary at values[k].
struct Sweep {
  // The speed factor c, the delay in ms, or guidance's position bound (TEB)
  // in metres.
  enum class Setting { kSpeed, kDelay, kTebPos };
  Setting setting = Setting::kSpeed;
  std::vector<double> values;
  std::vector<std::string> tasks, methods;
  std::map<std::string, std::map<std::string, std::vector<Summary>>> summaries;
};
// Whether `method` runs at every value of the sweep (else once, at the
// first): every method for the delay, those that depend on c for the
// speed, those that guide for the tracking-error bound.
bool RunsAtEveryValue(const Sweep& sweep, const std::string& method);
// The label of values[k]: "c = 0.50", "100 ms" or "TEB 0.020 m".
std::string SweepLabel(const Sweep& sweep, size_t k);
// Per task: rows = methods, columns = values, each "SR successes/episodes,
// TPR" (Markdown).
std::string SweepTable(const Sweep& sweep);

}  // namespace sail::eval

namespace sail {
template <>
struct EnumNames<eval::Transport> {
  static constexpr const char* kWhat = "transport";
  static constexpr std::array<std::pair<eval::Transport, const char*>, 2> kNames = {
      {{eval::Transport::kDds, "dds"}, {eval::Transport::kProcess, "process"}}};
};
}  // namespace sail
