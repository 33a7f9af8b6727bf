#include "sail/eval/slurm.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <set>
#include <sstream>
#include <thread>

#include "sail/common/check.h"
#include "sail/common/child_process.h"
#include "sail/common/files.h"
#include "sail/common/strings.h"
#include "sail/protocol/dds.h"
#include "worker.h"

namespace sail::eval {
namespace {

namespace fs = std::filesystem;

// Slurm's client commands come from PATH (or /usr/bin, where Debian's
// slurm-client puts them).
std::string FindSlurmCommand(const std::string& name) {
  if (std::string found = FindExecutable(name); !found.empty()) return found;
  SAIL_THROW("eval --slurm: '" << name
                               << "' is not on PATH; Slurm's client commands are needed "
                                  "(Debian: apt-get install slurm-client, and a cluster to "
                                  "submit to; scripts/slurm/local-cluster.sh starts one here)");
}

struct CommandResult {
  int exit_code = -1;
  std::string output;
};

// Runs a Slurm command with its output in `log_path`; waits up to timeout_s.
CommandResult RunCommand(const std::vector<std::string>& argv, const std::string& log_path,
                         double timeout_s) {
  ChildProcess p(argv, log_path);
  SAIL_THROW_UNLESS(p.started(), "eval --slurm: cannot run " << argv.front());
  SAIL_THROW_UNLESS(p.Wait(timeout_s), "eval --slurm: '" << Join(argv, " ") << "' still runs after "
                                                         << timeout_s << " s (is slurmctld up?)");
  return {p.exit_code(), p.log()};
}

std::string ReadText(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

void WriteText(const fs::path& path, const std::string& text) {
  const fs::path tmp = path.string() + ".tmp";
  WriteTextFile(tmp.string(), text);
  fs::rename(tmp, path);
}

std::string HostName() {
  char host[256] = {0};
  if (::gethostname(host, sizeof host - 1) != 0) return "localhost";
  return host;
}

// DDS domains for `count` server/client pairs that no other array task on
// this node holds: each domain is claimed by an exclusive lock on
// /tmp/sail-eval-domain-<d>.lock, kept until this process ends. Several
// array tasks share a node, and domains picked from process ids collide.
int ClaimDomains(int count) {
  for (int first = 10; first + count <= protocol::kMaxSecuredDomainId; ++first) {
    std::vector<int> fds;
    for (int d = first; d < first + count; ++d) {
      const std::string path = "/tmp/sail-eval-domain-" + std::to_string(d) + ".lock";
      const int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0666);
      if (fd < 0 || ::flock(fd, LOCK_EX | LOCK_NB) != 0) {
        if (fd >= 0) ::close(fd);
        break;
      }
      fds.push_back(fd);
    }
    if (static_cast<int>(fds.size()) == count) return first;  // held until exit
    for (int fd : fds) ::close(fd);
  }
  SAIL_THROW("slurm: no " << count << " consecutive free DDS domains on " << HostName()
                          << " (locks /tmp/sail-eval-domain-<d>.lock)");
}

fs::path SlurmDir(const EvalConfig& c) { return fs::path(c.results_path).parent_path() / "slurm"; }

// The job folders under <out>/slurm/, in the order they were made.
std::vector<fs::path> JobDirs(const EvalConfig& c) {
  std::vector<std::pair<int, fs::path>> dirs;
  if (!fs::is_directory(SlurmDir(c))) return {};
  for (const auto& entry : fs::directory_iterator(SlurmDir(c))) {
    const std::string name = entry.path().filename().string();
    if (!entry.is_directory() || name.rfind("job_", 0) != 0) continue;
    try {
      dirs.emplace_back(std::stoi(name.substr(4)), entry.path());
    } catch (const std::exception&) {
    }
  }
  std::sort(dirs.begin(), dirs.end());
  std::vector<fs::path> out;
  for (auto& [n, dir] : dirs) out.push_back(dir);
  return out;
}

// Whether Slurm still has job `id` queued or running. A controller that
// does not answer is asked again for up to a minute, then named.
bool JobActive(const std::string& id, const fs::path& log_dir) {
  CommandResult r;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::minutes(1);
  for (bool first = true; first || std::chrono::steady_clock::now() < deadline; first = false) {
    if (!first) std::this_thread::sleep_for(std::chrono::seconds(2));
    r = RunCommand({FindSlurmCommand("squeue"), "-h", "-j", id, "-o", "%i"},
                   (log_dir / "squeue.log").string(), 30.0);
    if (r.exit_code == 0) {
      // A line of the job's own (stderr may carry a site's notices).
      std::istringstream lines(r.output);
      for (std::string line; std::getline(lines, line);)
        if (line == id || line.rfind(id + "_", 0) == 0) return true;
      return false;
    }
    // squeue refuses a job it no longer knows: that one ended long ago.
    if (r.output.find("Invalid job id") != std::string::npos) return false;
  }
  SAIL_THROW("eval --slurm: Slurm does not say whether job array "
             << id << " still runs (squeue: " << r.output
             << "); once slurmctld answers, rerun the same command");
}

// The keys of the records in `path`, which records may be appended to.
std::set<std::string> RecordedKeys(const std::string& path) {
  std::set<std::string> keys;
  for (const EpisodeRecord& r : LoadResultsForAppending(path)) keys.insert(detail::KeyOf(r));
  return keys;
}

nlohmann::json EpisodesToJson(const std::vector<EpisodeId>& episodes) {
  nlohmann::json out = nlohmann::json::array();
  for (const EpisodeId& e : episodes) out.push_back({e.task, e.method, e.scenario, e.trial});
  return out;
}

std::vector<EpisodeId> EpisodesFromJson(const nlohmann::json& j) {
  std::vector<EpisodeId> out;
  for (const auto& e : j)
    out.push_back({e.at(0).get<std::string>(), e.at(1).get<std::string>(), e.at(2).get<int>(),
                   e.at(3).get<int>()});
  return out;
}

}  // namespace

std::vector<EpisodeId> GridEpisodes(const EvalConfig& c) {
  std::vector<EpisodeId> out;
  for (const std::string& task : c.tasks)
    for (const std::string& method : c.methods)
      for (int s = 0; s < c.scenarios; ++s)
        for (int t = 0; t < c.trials; ++t) out.push_back({task, method, s, t});
  return out;
}

std::vector<EpisodeId> ShardOf(const std::vector<EpisodeId>& episodes, int k, int n) {
  SAIL_THROW_UNLESS(n >= 1 && k >= 0 && k < n,
                    "slurm: array task " << k << " of " << n << " (needs 0 <= task < tasks)");
  std::vector<EpisodeId> out;
  for (size_t i = static_cast<size_t>(k); i < episodes.size(); i += static_cast<size_t>(n))
    out.push_back(episodes[i]);
  return out;
}

nlohmann::json EvalConfigToJson(const EvalConfig& c) {
  return {
      {"tasks", c.tasks},
      {"methods", c.methods},
      {"scenarios", c.scenarios},
      {"trials", c.trials},
      {"first_seed", c.first_seed},
      {"speed", c.speed},
      {"delay_s", c.delay_s},
      {"protocol", ToJson(c.protocol, c.guidance)},
      {"policies_dir", fs::absolute(c.policies_dir).string()},
      {"results_path", fs::absolute(c.results_path).string()},
      {"demo_length_samples", c.demo_length_samples},
      {"transport", EnumName(c.transport)},
      {"connect_timeout_s", c.connect_timeout_s},
      {"robot_security_dir",
       c.robot_security_dir.empty() ? std::string() : fs::absolute(c.robot_security_dir).string()},
      {"shared_memory", c.shared_memory},
      {"server_spin_wait_us", c.server_spin_wait_us}};
}

EvalConfig EvalConfigFromJson(const nlohmann::json& j) {
  EvalConfig c;
  try {
    c.tasks = j.at("tasks").get<std::vector<std::string>>();
    c.methods = j.at("methods").get<std::vector<std::string>>();
    c.scenarios = j.at("scenarios");
    c.trials = j.at("trials");
    c.first_seed = j.at("first_seed");
    c.speed = j.at("speed");
    c.delay_s = j.at("delay_s");
    c.protocol = ProtocolFromJson(j.at("protocol"), &c.guidance);
    c.policies_dir = j.at("policies_dir");
    c.results_path = j.at("results_path");
    c.demo_length_samples = j.at("demo_length_samples");
    c.transport = ParseEnum<Transport>(j.at("transport").get<std::string>());
    c.connect_timeout_s = j.at("connect_timeout_s");
    c.robot_security_dir = j.value("robot_security_dir", std::string());
    c.shared_memory = j.value("shared_memory", false);
    c.server_spin_wait_us = j.value("server_spin_wait_us", -1);
  } catch (const nlohmann::json::exception& e) {
    SAIL_THROW("slurm: not an evaluation configuration (" << e.what() << ")");
  }
  return c;
}

std::string BatchScript(const std::string& job_dir, int array_tasks, const SlurmOptions& o,
                        const std::string& sail) {
  SAIL_THROW_UNLESS(array_tasks >= 1, "slurm: a job array needs at least one task");
  SAIL_THROW_UNLESS(o.cpus_per_task >= 1 && o.cpus_per_task <= 16,
                    "--slurm-cpus-per-task must be in [1, 16] (each CPU one server/client "
                    "pair), got "
                        << o.cpus_per_task);
  SAIL_THROW_UNLESS(o.max_concurrent >= 0, "--slurm-concurrency must be >= 0");
  std::ostringstream s;
  s << "#!/bin/bash\n"
    << "# sail eval --slurm: array task k runs shard k of the episodes listed in\n"
    << "# " << job_dir << "/config.json into shard_<k>.jsonl there.\n"
    << "#SBATCH --job-name=sail-eval\n"
    << "#SBATCH --array=0-" << array_tasks - 1;
  if (o.max_concurrent > 0) s << "%" << o.max_concurrent;
  s << "\n#SBATCH --cpus-per-task=" << o.cpus_per_task << "\n"
    << "#SBATCH --ntasks=1\n"
    << "#SBATCH --open-mode=append\n"
    << "#SBATCH --output=" << job_dir << "/logs/task_%a.out\n";
  if (!o.partition.empty()) s << "#SBATCH --partition=" << o.partition << "\n";
  if (!o.time_limit.empty()) s << "#SBATCH --time=" << o.time_limit << "\n";
  s << "set -euo pipefail\n"
    << "export OPENBLAS_NUM_THREADS=1\n"
    << "exec '" << sail << "' eval --slurm-shard '" << job_dir << "'\n";
  return s.str();
}

int MergeShards(const EvalConfig& c) {
  std::set<std::string> done = RecordedKeys(c.results_path);
  int added = 0;
  std::ofstream out;
  for (const fs::path& dir : JobDirs(c)) {
    std::vector<fs::path> shards;
    for (const auto& entry : fs::directory_iterator(dir)) {
      const std::string name = entry.path().filename().string();
      if (name.rfind("shard_", 0) == 0 && entry.path().extension() == ".jsonl")
        shards.push_back(entry.path());
    }
    std::sort(shards.begin(), shards.end());
    for (const fs::path& shard : shards)
      for (const EpisodeRecord& r : LoadResults(shard.string())) {
        if (!done.insert(detail::KeyOf(r)).second) continue;
        if (!out.is_open()) {
          out.open(c.results_path, std::ios::app);
          SAIL_THROW_UNLESS(out, "eval --slurm: cannot write " << c.results_path);
        }
        out << ToJsonLine(r) << "\n";
        ++added;
      }
  }
  out.flush();
  SAIL_THROW_UNLESS(!out.is_open() || out.good(), "eval --slurm: cannot write " << c.results_path);
  return added;
}

SlurmJob SubmitToSlurm(const EvalConfig& c, const SlurmOptions& o,
                       const std::function<void(const std::string&)>& log,
                       const std::function<void(int recorded, int episodes)>& progress) {
  SAIL_THROW_UNLESS(!c.remote,
                    "--slurm and --remote are two ways to spread an evaluation: "
                    "choose one");
  SAIL_THROW_UNLESS(o.array_tasks >= 0, "--slurm-array-tasks must be >= 0 (0: one per episode)");
  const fs::path slurm_dir = SlurmDir(c);
  fs::create_directories(slurm_dir);
  // An earlier array of this evaluation still at work would run the same
  // episodes twice.
  if (!o.dry_run)
    for (const fs::path& dir : JobDirs(c)) {
      const std::string id = ReadText(dir / "job_id");
      if (!id.empty() && JobActive(id, dir))
        SAIL_THROW("eval --slurm: job array " << id << " (" << dir.string()
                                              << ") of this evaluation is still queued or "
                                                 "running: wait for it (squeue -j "
                                              << id << ") or cancel it (scancel " << id
                                              << "), then rerun");
    }
  const int merged = MergeShards(c);
  if (merged > 0) log("merged " + std::to_string(merged) + " records of earlier array tasks");
  CheckEvaluation(c);
  const nlohmann::json settings = CheckedSettings(c, ResultSettings(c));
  if (!o.dry_run) WriteSettings(c, settings);

  SlurmJob job;
  const std::set<std::string> done = RecordedKeys(c.results_path);
  std::vector<EpisodeId> pending;
  for (const EpisodeId& e : c.episodes.empty() ? GridEpisodes(c) : c.episodes)
    if (!done.count(detail::KeyOf(e))) pending.push_back(e);
  job.episodes = static_cast<int>(pending.size());
  if (pending.empty()) {
    job.complete = true;
    return job;
  }
  job.array_tasks = std::min<int>(o.array_tasks > 0 ? o.array_tasks : 64, job.episodes);

  // A new folder per submission, claimed (another coordinator of the same
  // output may be choosing one too).
  const std::vector<fs::path> earlier = JobDirs(c);
  int n = 1;
  if (!earlier.empty()) n = std::stoi(earlier.back().filename().string().substr(4)) + 1;
  if (!o.dry_run)
    while (!fs::create_directory(slurm_dir / ("job_" + std::to_string(n)))) ++n;
  job.dir = fs::absolute(slurm_dir / ("job_" + std::to_string(n))).string();
  SAIL_THROW_UNLESS(job.dir.find_first_of(" \t\n'%") == std::string::npos,
                    "eval --slurm: the job folder " << job.dir
                                                    << " has a space, a quote or a '%' (which "
                                                       "sbatch reads as a file name pattern); "
                                                       "give --out a plainer path");
  const std::string sail = o.sail_executable.empty() ? SelfExecutable() : o.sail_executable;
  job.script = BatchScript(job.dir, job.array_tasks, o, fs::absolute(sail).string());
  job.sbatch = {FindSlurmCommand("sbatch"), "--parsable"};
  job.sbatch.insert(job.sbatch.end(), o.sbatch_args.begin(), o.sbatch_args.end());
  job.sbatch.push_back(job.dir + "/eval.sbatch");
  if (o.dry_run) return job;

  fs::create_directories(fs::path(job.dir) / "logs");
  nlohmann::json config = {{"eval", EvalConfigToJson(c)},
                           {"array_tasks", job.array_tasks},
                           {"cpus_per_task", o.cpus_per_task},
                           {"episodes", EpisodesToJson(pending)}};
  WriteText(fs::path(job.dir) / "config.json", config.dump(1) + "\n");
  WriteText(fs::path(job.dir) / "eval.sbatch", job.script);

  // sbatch --parsable prints the job id (";cluster" on a federation).
  const CommandResult submitted = RunCommand(job.sbatch, job.dir + "/logs/sbatch.out", 120.0);
  // The id is the line of digits (";cluster" on a federation); a site's
  // submit plugins may print notices around it.
  std::string first;
  std::istringstream sbatch_lines(submitted.output);
  for (std::string line; std::getline(sbatch_lines, line);)
    if (!line.empty() && std::isdigit(static_cast<unsigned char>(line[0])) &&
        line.find_first_not_of("0123456789") == line.find(';'))
      first = line;
  SAIL_THROW_UNLESS(submitted.exit_code == 0 && !first.empty(),
                    "eval --slurm: sbatch did not submit the job array ("
                        << Join(job.sbatch, " ") << "): " << submitted.output);
  job.job_id = first.substr(0, first.find(';'));
  WriteText(fs::path(job.dir) / "job_id", job.job_id);
  log("submitted job array " + job.job_id + ": " + std::to_string(job.episodes) + " episodes in " +
      std::to_string(job.array_tasks) + " array tasks (" + job.dir + ")");
  if (!o.wait) return job;

  // Waits for the array: Slurm's queue once a second (sbatch --wait polls
  // at up to 32 s, which cost a small evaluation more than its episodes),
  // the shard files for progress.
  const auto shard_records = [&] {
    int lines = 0;
    for (int k = 0; k < job.array_tasks; ++k) {
      const std::string text =
          ReadText(fs::path(job.dir) / ("shard_" + std::to_string(k) + ".jsonl"));
      lines += static_cast<int>(std::count(text.begin(), text.end(), '\n'));
    }
    return lines;
  };
  while (JobActive(job.job_id, fs::path(job.dir) / "logs")) {
    if (progress) progress(shard_records(), job.episodes);
    std::this_thread::sleep_for(std::chrono::seconds(1));
  }
  if (progress) progress(shard_records(), job.episodes);
  const int added = MergeShards(c);
  log("merged " + std::to_string(added) + " records of job array " + job.job_id);
  const std::set<std::string> now_done = RecordedKeys(c.results_path);
  job.complete = true;
  for (const EpisodeId& e : pending)
    job.complete = job.complete && now_done.count(detail::KeyOf(e)) > 0;
  // What each task that left episodes unrecorded said last.
  for (int k = 0; k < job.array_tasks && !job.complete; ++k) {
    bool left = false;
    for (const EpisodeId& e : ShardOf(pending, k, job.array_tasks))
      left = left || now_done.count(detail::KeyOf(e)) == 0;
    if (!left) continue;
    std::string text =
        ReadText(fs::path(job.dir) / "logs" / ("task_" + std::to_string(k) + ".out"));
    while (!text.empty() && text.back() == '\n') text.pop_back();
    const size_t from = text.rfind('\n');
    job.failed.push_back(
        "array task " + std::to_string(k) + ": " +
        (text.empty() ? "no output" : text.substr(from == std::string::npos ? 0 : from + 1)));
  }
  return job;
}

std::vector<EpisodeRecord> RunSlurmShard(const std::string& job_dir, int k,
                                         const std::function<void(const EvalProgress&)>& progress) {
  const fs::path dir = fs::absolute(job_dir);
  nlohmann::json job;
  try {
    job = nlohmann::json::parse(ReadText(dir / "config.json"));
  } catch (const nlohmann::json::exception& e) {
    SAIL_THROW("slurm: " << (dir / "config.json").string() << ": not a job configuration ("
                         << e.what() << ")");
  }
  EvalConfig c;
  int n = 0, cpus = 1;
  std::vector<EpisodeId> episodes;
  try {
    c = EvalConfigFromJson(job.at("eval"));
    n = job.at("array_tasks").get<int>();
    cpus = job.at("cpus_per_task").get<int>();
    episodes = EpisodesFromJson(job.at("episodes"));
  } catch (const nlohmann::json::exception& e) {
    SAIL_THROW("slurm: " << (dir / "config.json").string() << ": not a job configuration ("
                         << e.what() << ")");
  }
  const std::string settings_path = SettingsPathFor(c.results_path);
  c.episodes = ShardOf(episodes, k, n);
  c.workers = std::max(1, std::min(cpus, static_cast<int>(c.episodes.size())));
  c.results_path = (dir / ("shard_" + std::to_string(k) + ".jsonl")).string();
  c.log_dir = (dir / "logs" / ("task_" + std::to_string(k))).string();
  fs::create_directories(c.log_dir);
  // The checkpoints here must be the ones the evaluation recorded.
  nlohmann::json recorded;
  try {
    recorded = nlohmann::json::parse(ReadText(settings_path));
  } catch (const nlohmann::json::exception& e) {
    SAIL_THROW("slurm array task " << k << ": " << settings_path
                                   << ": not the evaluation's settings file (" << e.what() << ")");
  }
  try {
    MergeResultSettings(recorded, ResultSettings(c), settings_path);
  } catch (const Error& e) {
    SAIL_THROW("slurm array task " << k << " on " << HostName()
                                   << " refuses to run, its checkpoints or settings are not the "
                                      "evaluation's: "
                                   << e.what());
  }
  if (c.episodes.empty()) return {};
  if (c.transport == Transport::kDds) c.first_domain = ClaimDomains(c.workers);
  return RunEvaluation(c, progress);
}

}  // namespace sail::eval
