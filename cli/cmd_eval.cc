// `sail eval`: the paper's comparison, every (task, method, scenario, trial)
// episode in lockstep with a modelled delay, recorded as JSON lines
// (resumable), summarised as Table 1 and the smoothness table, with a
// video per method and a Markdown report. `sail demo`: the same on the
// default world for a handful of seeds, DP-Fast against SAIL. `sail worker`:
// runs episodes for `sail eval --remote` on this or another host.
#include <atomic>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <memory>
#include <sstream>

#include "cli/commands.h"
#include "cli/enum_option.h"
#include "sail/client/method.h"
#include "sail/common/check.h"
#include "sail/common/files.h"
#include "sail/common/progress.h"
#include "sail/common/strings.h"
#include "sail/eval/remote.h"
#include "sail/eval/report.h"
#include "sail/eval/runner.h"
#include "sail/eval/slurm.h"
#include "sail/eval/sweep.h"
#include "sail/protocol/dds.h"

namespace sail::cli {
namespace {

struct EvalOptions {
  std::string tasks = "stacking_cups", methods = "dp_fast,sail", out = "out/eval";
  std::string speeds;     // --speeds: a sweep over c (empty: one evaluation at config.speed)
  std::string delays_ms;  // --delays-ms: a sweep over the delay (empty: one at delay_ms)
  std::string teb_pos_m;  // --teb-pos-m: one bound, or a sweep over several
  std::string protocol = "fixed-delay";
  eval::EvalConfig config;
  double delay_ms = 100.0;
  bool video = true;
  // --slurm: the episodes go out as a Slurm job array (sail/eval/slurm.h).
  bool slurm = false;
  eval::SlurmOptions slurm_options;
  std::string slurm_shard;  // --slurm-shard: run one array task of this job folder
  int slurm_task = -1;      // its index (default: $SLURM_ARRAY_TASK_ID)
};

using eval::EvalOutcome;

// The runner's configuration of the options (lists split, units converted).
eval::EvalConfig ConfigOf(const EvalOptions& o) {
  eval::EvalConfig c = o.config;
  // $SAIL_DDS_SHM: shared memory wherever there are pairs to put on it.
  if (c.transport == eval::Transport::kDds && protocol::SharedMemoryFromEnvironment())
    c.shared_memory = true;
  c.tasks = SplitList(o.tasks);
  c.methods = SplitList(o.methods);
  SAIL_THROW_UNLESS(!c.tasks.empty() && !c.methods.empty(), "--tasks and --methods are empty");
  SAIL_THROW_UNLESS(o.delay_ms >= 0, "--delay-ms must be >= 0");
  c.delay_s = o.delay_ms / 1000.0;
  if (!o.teb_pos_m.empty()) {
    size_t used = 0;
    try {
      c.guidance.teb_pos_m = std::stod(o.teb_pos_m, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    SAIL_THROW_UNLESS(used == o.teb_pos_m.size() && c.guidance.teb_pos_m > 0,
                      "--teb-pos-m must be one bound > 0 in metres (a list sweeps it in sail "
                      "eval), got '"
                          << o.teb_pos_m << "'");
  }
  c.results_path = o.out + "/results.jsonl";
  return c;
}

// Runs the grid with a progress bar (running SR per method), writes the
// tables and the report into o.out, prints Table 1.
EvalOutcome RunEval(const EvalOptions& o, const std::string& title) {
  const eval::EvalConfig c = ConfigOf(o);
  std::filesystem::create_directories(o.out);
  // On Slurm: the episodes without a record run as a job array; once every
  // one is recorded, the tables, videos and report are made as below.
  if (o.slurm) {
    const eval::SlurmOptions& so = o.slurm_options;
    std::unique_ptr<ProgressBar> waiting;
    const eval::SlurmJob job = eval::SubmitToSlurm(
        c, so,
        [](const std::string& line) {
          std::fprintf(stderr, "sail eval --slurm: %s\n", line.c_str());
        },
        [&](int recorded, int episodes) {
          if (!waiting) waiting = std::make_unique<ProgressBar>("slurm", episodes, 1);
          waiting->Update(recorded, "episodes recorded by the array tasks");
        });
    if (waiting) waiting->Finish();
    if (so.dry_run) {
      if (job.complete)
        std::printf("every episode has a record: nothing to submit\n");
      else
        std::printf("%d episodes in %d array tasks; the batch script (%s/eval.sbatch):\n\n%s\n%s\n",
                    job.episodes, job.array_tasks, job.dir.c_str(), job.script.c_str(),
                    Join(job.sbatch, " ").c_str());
      return {};
    }
    if (!job.complete) {
      SAIL_THROW_UNLESS(!so.wait, "eval --slurm: job array "
                                      << job.job_id << " ended with episodes still unrecorded ("
                                      << Join(job.failed, "; ")
                                      << "); rerun the same command to submit the rest");
      std::printf(
          "job array %s submitted (%d episodes); rerun the same command once it has ended "
          "(squeue -j %s) to merge its records and write the tables\n",
          job.job_id.c_str(), job.episodes, job.job_id.c_str());
      return {};
    }
  }

  const int total = static_cast<int>(c.tasks.size() * c.methods.size()) * c.scenarios * c.trials;
  ProgressBar bar("eval", total, std::max(1, total / 20));
  std::map<std::string, std::pair<int, int>> running;  // method -> (successes, episodes)
  const std::vector<eval::EpisodeRecord> records = eval::RunEvaluation(
      c,
      [&](const eval::EvalProgress& p) {
        if (p.last) {
          auto& [ok, n] = running[p.last->method];
          ok += p.last->success;
          ++n;
        }
        std::string status;
        for (const auto& [m, sr] : running)
          status += m + " " + std::to_string(sr.first) + "/" + std::to_string(sr.second) + "  ";
        if (p.to_film > 0)
          status += "videos " + std::to_string(p.filmed) + "/" + std::to_string(p.to_film);
        bar.Update(p.done, status);
      },
      o.video ? o.out + "/videos" : "");
  bar.Finish();

  const std::map<std::string, double> demo_s = eval::DemoLengths(c, o.out + "/demo_lengths.json");
  const eval::Tables tables = eval::MakeTables(records, c, demo_s);
  WriteTextFile(o.out + "/table1.md", tables.table1_md);
  WriteTextFile(o.out + "/table1.csv", tables.table1_csv);
  WriteTextFile(o.out + "/smoothness.md", tables.smoothness_md);
  if (!tables.ablation_md.empty()) WriteTextFile(o.out + "/ablation.md", tables.ablation_md);
  WriteTextFile(o.out + "/report.md",
                eval::EvalReport(title, c, o.delay_ms, tables, demo_s, o.out, o.video));
  std::printf("\n%s\n%s\nreport: %s/report.md\n", tables.table1_md.c_str(),
              tables.smoothness_md.c_str(), o.out.c_str());
  return {records, demo_s};
}

// --speeds / --delays-ms / --teb-pos-m: one evaluation per value in
// <out>/c<c>/, <out>/d<ms>ms/ or <out>/teb<m>m/ (each resumable on its own;
// with --speeds the methods that do not depend on c only at the first),
// then the sweep's table, plots and report (eval::RunSweep).
void RunSweep(const EvalOptions& o, eval::Sweep::Setting setting, const std::string& title) {
  eval::Sweep sweep;
  sweep.setting = setting;
  switch (setting) {
    case eval::Sweep::Setting::kSpeed:
      sweep.values = eval::SweepValues(o.speeds, "--speeds", setting);
      break;
    case eval::Sweep::Setting::kDelay:
      sweep.values = eval::SweepValues(o.delays_ms, "--delays-ms", setting);
      break;
    case eval::Sweep::Setting::kTebPos:
      sweep.values = eval::SweepValues(o.teb_pos_m, "--teb-pos-m", setting);
      break;
  }
  SAIL_THROW_UNLESS(
      setting != eval::Sweep::Setting::kSpeed || o.config.protocol.tasks.empty(),
      "--speeds: the " << o.config.protocol.name << " protocol sets the speed factor per task");
  SAIL_THROW_UNLESS(
      setting != eval::Sweep::Setting::kDelay || o.config.protocol.delay_actions == 0,
      "--delays-ms: the " << o.config.protocol.name << " protocol gives the delay in actions");
  sweep.tasks = SplitList(o.tasks);
  sweep.methods = SplitList(o.methods);
  // Every value's evaluation, checked before the first one runs.
  std::vector<EvalOptions> runs;
  for (const eval::SweepPoint& p : eval::PlanSweep(sweep)) {
    EvalOptions run = o;
    run.speeds.clear();
    run.delays_ms.clear();
    run.teb_pos_m.clear();
    switch (setting) {
      case eval::Sweep::Setting::kSpeed:
        run.config.speed = p.value;
        break;
      case eval::Sweep::Setting::kDelay:
        run.delay_ms = p.value;
        break;
      case eval::Sweep::Setting::kTebPos:
        run.teb_pos_m = std::to_string(p.value);
        break;
    }
    run.out = o.out + "/" + p.dir;
    run.methods = Join(p.methods, ",");
    run.video = o.video && p.index == 0;
    if (!p.methods.empty()) eval::CheckEvaluation(ConfigOf(run));
    runs.push_back(std::move(run));
  }
  const std::string table = eval::RunSweep(&sweep, title, o.out, [&](const eval::SweepPoint& p) {
    return RunEval(runs[p.index], title + " at " + eval::SweepLabel(sweep, p.index));
  });
  const std::string name = eval::SweepName(sweep);
  std::printf("\n%s sweep (%s/report.md, %s_sweep.md, {sr,tpr}_vs_%s_<task>.png):\n%s",
              name.c_str(), o.out.c_str(), name.c_str(), name.c_str(), table.c_str());
}

// --eval-domain, --eval-dds-config and --eval-security: where and how
// `sail eval --remote` and `sail worker` meet.
void AddWorkerChannelOptions(CLI::App* c, int* domain, std::string* dds_config,
                             std::string* security_dir, const std::string& domain_help) {
  c->add_option("--eval-domain", *domain, domain_help)
      ->capture_default_str()
      ->check(CLI::Range(0, protocol::kMaxDomainId));
  c->add_option("--eval-dds-config", *dds_config,
                "Cyclone XML of the worker channel, e.g. protocol/config/cyclonedds-network.xml "
                "with SAIL_DDS_INTERFACE set (default: $SAIL_DDS_CONFIG or loopback)");
  c->add_option("--eval-security", *security_dir,
                "DDS Security on the worker channel: a directory of keys made by "
                "scripts/make-eval-keys.sh (authenticated, access-controlled, encrypted; only "
                "peers whose keys the same CA signed are heard; --eval-domain <= " +
                    std::to_string(protocol::kMaxSecuredDomainId) + ")")
      ->check(CLI::ExistingDirectory);
}

void AddCommonOptions(CLI::App* c, EvalOptions* o) {
  c->add_option("--speed", o->config.speed,
                "speed factor c of dp_fast and bid_fast, SAIL's c_fast (unless the protocol "
                "sets it per task)")
      ->capture_default_str();
  c->add_option("--delay-ms", o->delay_ms,
                "modelled sensing-to-action delay (sim time; unless the protocol gives it in "
                "actions)")
      ->capture_default_str();
  c->add_option("--protocol", o->protocol,
                "fixed-delay: --delay-ms and --speed for every task and method, Diffusion Policy "
                "waiting out each inference; paper: the SAIL paper's simulation protocol "
                "(eval/protocols/paper.yaml: a delay of 4 actions, every method executing "
                "meanwhile, per task c, SAIL's gains, CFG weight and tracking-error bounds; "
                "Lift, Can, Square and Stack); or a protocol .yaml")
      ->capture_default_str();
  c->add_option("--guidance-weight", o->config.guidance.weight,
                "CFG weight w of the guided methods (SAIL and its ablations that guide; "
                "default: the protocol's, else the method's 1)")
      ->check(CLI::NonNegativeNumber);
  c->add_option("--teb-pos-m", o->teb_pos_m,
                "position tracking-error bound of error-adaptive guidance in m (default: the "
                "protocol's, else 0.02); in sail eval a comma-separated list (e.g. "
                "0.01,0.02,0.04) sweeps it: one evaluation per bound in <out>/teb<m>m/, the "
                "guided methods at each, then teb_sweep.md, SR and TPR against it and a report");
  c->add_option("--teb-ori-rad", o->config.guidance.teb_ori_rad,
                "orientation tracking-error bound of error-adaptive guidance in rad (default: "
                "the protocol's, else 0.05)")
      ->check(CLI::PositiveNumber);
  c->add_option(
       "--policies", o->config.policies_dir,
       "checkpoints root: <dir>/<task>_<action source>/ (commanded, reached, awe, aggregated)")
      ->capture_default_str();
  c->add_option(
       "--out", o->out,
       "output directory (results.jsonl, results.settings.json, tables, report, videos); rerun "
       "with the same settings to resume")
      ->capture_default_str();
  c->add_option("--seed", o->config.first_seed, "first scenario seed")->capture_default_str();
  c->add_option("--workers", o->config.workers,
                "local episodes in parallel (server/client pairs); 0 with --remote")
      ->capture_default_str();
  AddEnumOption(c, "--transport", &o->config.transport,
                "dds: each worker a lockstep `sail server` process and a client over DDS; "
                "process: the world stepped in this process (same episodes, no DDS)");
  c->add_option("--domain", o->config.first_domain,
                "DDS domain of worker 0, +1 per worker (default: from the process id)");
  c->add_option("--robot-security", o->config.robot_security_dir,
                "DDS Security on the robot command path of the local server/client pairs: a "
                "directory with the bundles 'server' and 'commander' of one robot CA "
                "(scripts/make-robot-keys.sh <dir> server:server commander:commander; docs/dds.md, "
                "Security); domains at most " +
                    std::to_string(protocol::kMaxSecuredDomainId) + " (default: open domains)");
  c->add_flag("--shm", o->config.shared_memory,
              "the local server/client pairs (--transport dds) exchange samples through iceoryx "
              "shared memory when a RouDi runs (scripts/shm.sh start), else UDP, said once; "
              "changes no record (default: $SAIL_DDS_SHM=1)");
  c->add_option("--server-spin-wait-us", o->config.server_spin_wait_us,
                "how long each local server polls for a lockstep tick's commands before it "
                "sleeps (sail server --spin-wait-us; default: 0 when the workers' server/client "
                "pairs outnumber the pairs of CPUs it may use, else the server's 100); changes "
                "no record")
      ->check(CLI::Range(0, 10000));
  c->add_flag("--remote", o->config.remote,
              "also hand episodes to every `sail worker` found on --eval-domain (this host or "
              "others; --workers 0 runs every episode remotely)");
  AddWorkerChannelOptions(c, &o->config.eval_domain, &o->config.eval_dds_config,
                          &o->config.eval_security_dir,
                          "DDS domain where workers announce themselves (with --remote)");
  c->add_option("--worker-timeout-s", o->config.worker_timeout_s,
                "a remote worker unheard this long is lost; its episode runs again elsewhere")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
}

// `sail worker`: serves episodes to `sail eval --remote` coordinators until
// SIGINT/SIGTERM (or --max-jobs).
std::atomic<bool> g_stop_worker{false};

void RegisterWorkerCommand(CLI::App& app) {
  auto w = std::make_shared<eval::WorkerConfig>();
  CLI::App* c = app.add_subcommand(
      "worker",
      "Run evaluation episodes for `sail eval --remote` coordinators on this host: announces "
      "itself on the evaluation DDS domain and runs each episode it is given on its own lockstep "
      "`sail server` and client pair, with this host's checkpoints (refused when they differ "
      "from the coordinator's). Runs until interrupted.");
  c->add_option("--name", w->name, "unique worker name (default: <host>/<pid>)");
  AddWorkerChannelOptions(c, &w->eval_domain, &w->dds_config, &w->security_dir,
                          "DDS domain of the worker channel");
  c->add_option("--policies", w->policies_dir, "checkpoints root")->capture_default_str();
  c->add_option("--log-dir", w->log_dir, "where its servers write their logs")
      ->capture_default_str();
  c->add_option("--domain", w->first_domain,
                "DDS domain of its own server/client pair (default: from the process id)");
  c->add_option("--robot-security", w->robot_security_dir,
                "DDS Security on its own pair's robot command path: as sail eval "
                "--robot-security, keys on this host (default: an open domain)");
  c->add_option("--server-spin-wait-us", w->server_spin_wait_us,
                "how long its server polls for a lockstep tick's commands before it sleeps (sail "
                "server --spin-wait-us; default: 0 when this host lets it use fewer than two "
                "CPUs, one for its server and one for its client, else the server's 100; other "
                "workers on the host are not counted)")
      ->check(CLI::Range(0, 10000));
  c->add_option("--max-jobs", w->max_jobs, "stop after this many episodes (0: never)")
      ->capture_default_str();
  c->callback([w] {
    std::signal(SIGINT, [](int) { g_stop_worker = true; });
    std::signal(SIGTERM, [](int) { g_stop_worker = true; });
    std::filesystem::create_directories(w->log_dir);
    const int ran = eval::ServeEvaluations(
        *w, [] { return g_stop_worker.load(); },
        [](const std::string& line) { std::fprintf(stderr, "sail worker: %s\n", line.c_str()); });
    std::fprintf(stderr, "sail worker: %d episode(s) run\n", ran);
  });
}

// --slurm-shard: one array task of a submitted job array.
void RunShard(const EvalOptions& o) {
  int task = o.slurm_task;
  if (task < 0) {
    const char* id = std::getenv("SLURM_ARRAY_TASK_ID");
    SAIL_THROW_UNLESS(id && *id,
                      "--slurm-shard runs inside a Slurm array task "
                      "($SLURM_ARRAY_TASK_ID unset); give --slurm-task to run one by "
                      "hand");
    task = std::atoi(id);
  }
  const std::vector<eval::EpisodeRecord> records =
      eval::RunSlurmShard(o.slurm_shard, task, [](const eval::EvalProgress& p) {
        if (p.last)
          std::printf("%d/%d %s %s scenario %d trial %d: %s in %.2f s\n", p.done, p.total,
                      p.last->task.c_str(), p.last->method.c_str(), p.last->scenario, p.last->trial,
                      p.last->success ? "success" : "failure", p.last->time_s);
        else if (p.to_film == 0)
          std::printf("array task: %d episodes, %d of them recorded before\n", p.total, p.done);
        std::fflush(stdout);
      });
  std::printf("array task %d: %zu episodes recorded\n", task, records.size());
}

void AddSlurmOptions(CLI::App* c, EvalOptions* o) {
  c->add_flag("--slurm", o->slurm,
              "run the episodes without a record as a Slurm job array (sbatch --array): each "
              "array task runs a shard of them on its own server/client pairs into a shard file; "
              "waits for the array, merges the shards into results.jsonl and writes the same "
              "tables, videos and report as a local run (docs/evaluation.md). Rerun to submit "
              "what a cancelled or failed task left");
  c->add_option("--slurm-partition", o->slurm_options.partition, "sbatch --partition");
  c->add_option("--slurm-time", o->slurm_options.time_limit,
                "sbatch --time of each array task (e.g. 2:00:00)");
  c->add_option("--slurm-cpus-per-task", o->slurm_options.cpus_per_task,
                "sbatch --cpus-per-task; each array task runs as many server/client pairs")
      ->capture_default_str()
      ->check(CLI::Range(1, 16));
  c->add_option("--slurm-array-tasks", o->slurm_options.array_tasks,
                "array tasks to split the episodes into (0: one per episode, at most 64)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  c->add_option("--slurm-concurrency", o->slurm_options.max_concurrent,
                "at most this many array tasks at once (the array's %N; 0: Slurm decides)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  c->add_option("--sbatch-arg", o->slurm_options.sbatch_args,
                "an extra sbatch argument, passed as it is (repeatable; e.g. "
                "--sbatch-arg=--qos=long)")
      ->allow_extra_args(false);
  c->add_option("--slurm-sail", o->slurm_options.sail_executable,
                "the sail executable array tasks run (default: this one; it, the checkpoints "
                "and --out must be at the same paths on every node)");
  c->add_flag("--slurm-dry-run", o->slurm_options.dry_run,
              "print the batch script and the sbatch command, submit nothing");
  c->add_flag("!--slurm-no-wait", o->slurm_options.wait,
              "return once the array is submitted; rerun the same command after it ends to "
              "merge and write the tables");
  c->add_option("--slurm-shard", o->slurm_shard,
                "(what the batch script runs) one array task of a submitted job folder "
                "<out>/slurm/job_<n>: its shard of the episodes into shard_<k>.jsonl")
      ->check(CLI::ExistingDirectory);
  c->add_option("--slurm-task", o->slurm_task,
                "with --slurm-shard: the array task index (default: $SLURM_ARRAY_TASK_ID)")
      ->check(CLI::NonNegativeNumber);
}

}  // namespace

void RegisterEvalCommands(CLI::App& app) {
  auto e = std::make_shared<EvalOptions>();
  e->config.workers = 2;
  CLI::App* c = app.add_subcommand(
      "eval",
      "Evaluate methods on tasks: every (task, method, scenario, trial) episode in lockstep with "
      "a modelled delay; one JSON line per episode as it finishes (rerun to resume); Table 1 "
      "(SR, TPR, ATR, SOD), the smoothness table (SPARC, LDLJ, CON, WED), a video and a film "
      "strip per method and a report.");
  c->add_option("--tasks", e->tasks, "comma-separated tasks")->capture_default_str();
  c->add_option("--methods", e->methods, "comma-separated methods: " + Join(client::MethodNames()))
      ->capture_default_str();
  c->add_option("--scenarios", e->config.scenarios, "world seeds per task")->capture_default_str();
  c->add_option("--trials", e->config.trials, "policy seeds per scenario")->capture_default_str();
  c->add_flag("!--no-video", e->video, "skip the videos and film strips");
  c->add_option("--speeds", e->speeds,
                "comma-separated speed factors (e.g. 0.25,0.5,1): one evaluation per c in "
                "<out>/c<c>/, then speed_sweep.md, SR and TPR against c per task and a "
                "report.md linking them (instead of --speed)");
  c->add_option("--delays-ms", e->delays_ms,
                "comma-separated modelled delays in ms (e.g. 0,100,200,400): one evaluation per "
                "delay in <out>/d<ms>ms/, every method at each, then delay_sweep.md, SR and "
                "TPR against the delay per task and a report.md linking them (instead of "
                "--delay-ms)");
  AddCommonOptions(c, e.get());
  AddSlurmOptions(c, e.get());
  c->callback([e] {
    if (!e->slurm_shard.empty()) return RunShard(*e);
    const bool teb_sweep = e->teb_pos_m.find(',') != std::string::npos;
    SAIL_THROW_UNLESS(!e->slurm || (e->speeds.empty() && e->delays_ms.empty() && !teb_sweep),
                      "--slurm runs one evaluation: submit each value of a sweep with its own "
                      "--out");
    SAIL_THROW_UNLESS(!e->speeds.empty() + !e->delays_ms.empty() + teb_sweep <= 1,
                      "--speeds, --delays-ms and a --teb-pos-m list sweep one setting at a time");
    e->config.protocol = eval::LoadProtocol(e->protocol);
    if (!e->speeds.empty())
      RunSweep(*e, eval::Sweep::Setting::kSpeed, "sail eval");
    else if (!e->delays_ms.empty())
      RunSweep(*e, eval::Sweep::Setting::kDelay, "sail eval");
    else if (teb_sweep)
      RunSweep(*e, eval::Sweep::Setting::kTebPos, "sail eval");
    else
      RunEval(*e, "sail eval");
  });

  auto d = std::make_shared<EvalOptions>();
  d->out = "out/demo";
  // The default (Lift, 10 scenarios, c 0.5, 100 ms) is where the shipped
  // checkpoints show what SAIL is for: faster than the demonstrations (SOD
  // above 1.5) and at least as reliable as DP-Fast (docs/sail.md, "The main
  // job").
  d->config.scenarios = 10;
  d->config.workers = 2;
  auto world = std::make_shared<std::string>("lift");
  CLI::App* demo = app.add_subcommand(
      "demo",
      "The main job: DP-Fast against SAIL on the default world (Franka Lift) with the shipped "
      "checkpoints, ten seeds at a fixed modelled delay: lockstep `sail server` processes "
      "driven by the client runtime over DDS; prints the comparison table, writes a video and a "
      "film strip per method and a report.");
  demo->add_option("--world", *world,
                   "a task world with shipped checkpoints (lift, can, square, stack, "
                   "stacking_cups, plate_fruits, bimanual_serve; dual_ur5_serve is another name "
                   "for bimanual_serve)")
      ->capture_default_str();
  demo->add_option("--seeds", d->config.scenarios, "scenarios per method")->capture_default_str();
  AddCommonOptions(demo, d.get());
  demo->get_option("--out")
      ->description(
          "output directory (results.jsonl, results.settings.json, tables, report, videos); "
          "rerun with the same settings to resume")
      ->default_str("out/demo/<task>_c<speed>_<delay>ms");
  demo->callback([d, world, demo] {
    EvalOptions o = *d;
    o.config.protocol = eval::LoadProtocol(o.protocol);
    o.tasks = *world == "dual_ur5_serve" ? "bimanual_serve" : *world;
    // Without --out, each (task, speed, delay) its own directory: a rerun of
    // the same demo resumes it, another setting never meets its records.
    if (demo->count("--out") == 0) {
      char dir[96];
      if (o.config.protocol.name == "fixed-delay")
        std::snprintf(dir, sizeof dir, "/%s_c%.2f_%.0fms", o.tasks.c_str(), o.config.speed,
                      o.delay_ms);
      else
        std::snprintf(dir, sizeof dir, "/%s_%s", o.tasks.c_str(), o.config.protocol.name.c_str());
      o.out += dir;
    }
    RunEval(o, "sail demo: DP-Fast vs SAIL on " + o.tasks);
  });

  RegisterWorkerCommand(app);
}

}  // namespace sail::cli
