// Evaluation on a Slurm cluster (`sail eval --slurm`): the episodes an
// evaluation still lacks go out as one Slurm job array (`sbatch --array`).
// Each array task runs a deterministic shard of them on its own local
// server/client pairs (one per CPU Slurm gives it) and appends its records to
// a shard file of its own; the coordinator folds the shards into the
// evaluation's results file, and a run with every episode recorded writes
// the same tables, videos and report as a local run. Episodes are pure
// functions of their settings, so the merged records equal a local run's.
//
// Scheduling, accounting, queue policy, retries and fault handling are
// Slurm's. A rerun submits only the episodes without a record: a cancelled
// or failed array task (`scancel`, a lost node) leaves its finished
// episodes in its shard file, and the rerun merges them and submits the
// rest. Every array task checks the checkpoint digests of the evaluation's
// settings file (results.settings.json) against the checkpoints it sees
// and refuses to run on others.
//
// Files, under the evaluation's output directory (beside results.jsonl):
//   slurm/job_<n>/config.json     the evaluation and this submission's shards
//   slurm/job_<n>/eval.sbatch     the batch script (`--slurm-dry-run` prints it)
//   slurm/job_<n>/job_id          Slurm's job id, once submitted
//   slurm/job_<n>/shard_<k>.jsonl array task k's records
//   slurm/job_<n>/logs/           array task k's output (task_<k>.out, appended across
//                                 requeues) and its servers' logs (task_<k>/)
// The folders stay (their logs say why a task failed); merging is
// idempotent, a record already in results.jsonl is never added twice.
//
// The executable, the checkpoints and the output directory must be at the
// same paths on every node (a shared file system, as clusters have).
#pragma once

#include <string>
#include <vector>

#include "sail/eval/runner.h"

namespace sail::eval {

struct SlurmOptions {
  std::string partition;   // sbatch --partition (empty: the cluster's default)
  std::string time_limit;  // sbatch --time per array task, e.g. "2:00:00" (empty: default)
  int cpus_per_task = 1;   // sbatch --cpus-per-task; also the task's local workers
  // Array tasks; 0: one per pending episode, at most 64.
  int array_tasks = 0;
  int max_concurrent = 0;                // the array's %N (0: no limit)
  std::vector<std::string> sbatch_args;  // passed to sbatch as they are (e.g. --qos=long)
  std::string sail_executable;           // what array tasks run (empty: this executable)
  bool dry_run = false;                  // print the batch script and sbatch line, submit nothing
  bool wait = true;                      // wait for the array (squeue once a second), then merge
};

// Every episode of the configured grid in its order: task, method, scenario, trial.
std::vector<EpisodeId> GridEpisodes(const EvalConfig& config);
// Array task k's share of `episodes`, for n array tasks: every n-th from
// the k-th. For any n, each episode is in exactly one shard; the same
// list and n give the same shards. Throws sail::Error unless 0 <= k < n.
std::vector<EpisodeId> ShardOf(const std::vector<EpisodeId>& episodes, int k, int n);

// The parts of an evaluation's configuration an array task needs (the
// grid, speed, delay, protocol, guidance, seeds, policies, transport), as
// JSON and back (paths absolute). Throws sail::Error for anything else.
nlohmann::json EvalConfigToJson(const EvalConfig& config);
EvalConfig EvalConfigFromJson(const nlohmann::json& json);

// One submission of the pending episodes.
struct SlurmJob {
  std::string dir;     // <out>/slurm/job_<n>
  std::string job_id;  // Slurm's, empty when not submitted (dry run)
  int array_tasks = 0;
  int episodes = 0;
  std::string script;               // the batch script's text
  std::vector<std::string> sbatch;  // the sbatch command line
  bool complete = false;            // after the wait, every episode of the grid recorded
  std::vector<std::string>
      failed;  // after the wait, the last log line of each task that left episodes
};

// The batch script of a job array running `sail eval --slurm-shard <dir>`.
std::string BatchScript(const std::string& job_dir, int array_tasks, const SlurmOptions& options,
                        const std::string& sail_executable);

// Folds the records of every shard file under <out>/slurm/ into
// config.results_path (records already there are kept, a shard's
// repeats of them are not added). Returns how many records it added.
int MergeShards(const EvalConfig& config);

// The coordinator: refuses while an earlier job array of the same output
// is still queued or running (naming its job id), merges the shards, checks
// the evaluation (CheckEvaluation) and the settings against the recorded
// ones, writes them, and submits the episodes without a record as a job
// array; with options.wait it waits until Slurm no longer has it queued or
// running (squeue once a second; `progress` gets the records its shards hold)
// and merges again. `log` gets one line per step. Throws sail::Error when
// sbatch is missing or refuses the job.
SlurmJob SubmitToSlurm(const EvalConfig& config, const SlurmOptions& options,
                       const std::function<void(const std::string&)>& log,
                       const std::function<void(int recorded, int episodes)>& progress = {});

// One array task (`sail eval --slurm-shard <job_dir>`): runs its shard of
// the job's episodes (task index `task_index`, normally
// $SLURM_ARRAY_TASK_ID) into shard_<k>.jsonl, skipping those already there
// (a requeued task resumes). Refuses, before any episode, checkpoints whose
// digests differ from the evaluation's settings file. Returns the records
// of its shard.
std::vector<EpisodeRecord> RunSlurmShard(const std::string& job_dir, int task_index,
                                         const std::function<void(const EvalProgress&)>& progress);

}  // namespace sail::eval
