#include "sail/eval/runner.h"

#include <unistd.h>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <memory>
#include <mutex>
#include <set>
#include <thread>
#include <tuple>

#include <nlohmann/json.hpp>

#include "coordinator.h"
#include "job_queue.h"
#include "sail/client/dds_episode.h"
#include "sail/client/policy_runtime.h"
#include "sail/common/check.h"
#include "sail/common/child_process.h"
#include "sail/common/data_paths.h"
#include "sail/eval/remote.h"
#include "sail/eval/slurm.h"
#include "sail/protocol/dds.h"
#include "sail/rollout/demos.h"
#include "sail/server/image_io.h"
#include "worker.h"

namespace sail::eval {
namespace {

// Films an episode at 20 frames per second of sim time from the first camera,
// and keeps a film strip of it for the report.
class Film {
 public:
  Film(const server::SimWorld& world, const std::string& path, const std::string& strip_path)
      : frames_(rollout::MakeFrameSource(world)),
        camera_(world.spec().cameras.at(0).name),
        path_(path),
        strip_path_(strip_path) {}
  void Capture(const server::SimWorld& w) {
    if (w.time_s() + 1e-9 < next_s_) return;
    next_s_ += rollout::kDemoPeriodS;
    dataset::ImageStack s;
    frames_->Render(w, camera_, &s);
    if (!video_)
      video_ = std::make_unique<server::VideoRecorder>(path_, s.width_px, s.height_px,
                                                       1.0 / rollout::kDemoPeriodS);
    server::CameraImage f;
    f.width_px = s.width_px;
    f.height_px = s.height_px;
    f.rgb = std::move(s.rgb);
    video_->Add(f);
    strip_.Add(f, w.time_s());
  }
  void WriteStrip() const {
    if (video_) strip_.Write(strip_path_);
  }

 private:
  std::unique_ptr<rollout::FrameSource> frames_;
  std::string camera_, path_, strip_path_;
  std::unique_ptr<server::VideoRecorder> video_;
  server::FilmStrip strip_{6};
  double next_s_ = 0.0;
};

}  // namespace

RobotKeys RobotKeysOf(const std::string& dir, int domain) {
  if (dir.empty()) return {};
  const std::string make =
      "scripts/make-robot-keys.sh " + dir + " server:server commander:commander";
  RobotKeys keys{(std::filesystem::path(dir) / "server").string(),
                 (std::filesystem::path(dir) / "commander").string()};
  for (const std::string& bundle : {keys.server, keys.commander})
    SAIL_THROW_UNLESS(std::filesystem::is_regular_file(bundle + "/identity.pem"),
                      "--robot-security " << dir << ": no key bundle " << bundle
                                          << " (make both with `" << make << "`)");
  SAIL_THROW_UNLESS(domain <= protocol::kMaxSecuredDomainId,
                    "--robot-security: domain "
                        << domain << " is above " << protocol::kMaxSecuredDomainId
                        << ", the most DDS Security's access control accepts; give --domain "
                           "so that every server's domain is at most that");
  return keys;
}

std::string WeakSource(const client::MethodSpec& m) { return client::CheckpointKind(m) + "_weak"; }

std::string CheckpointName(const std::string& task, const std::string& kind) {
  return task + "_" + kind;
}

std::string VideoName(const std::string& task, const std::string& method) {
  return task + "_" + method + ".mp4";
}

std::string FilmStripName(const std::string& task, const std::string& method) {
  return task + "_" + method + ".jpg";
}

std::string CheckpointFor(const EvalConfig& c, const std::string& task, const std::string& kind) {
  std::string root = c.policies_dir;
  if (!std::filesystem::exists(root)) root = DataPath(c.policies_dir);
  const std::string dir = root + "/" + CheckpointName(task, kind);
  SAIL_THROW_UNLESS(std::filesystem::exists(dir + "/policy.json"),
                    "no " << kind << " policy for task '" << task << "' at " << dir
                          << " (train one with 'sail train', see policy/checkpoints/README.md)");
  return dir;
}

std::vector<std::string> CheckpointSources(const std::string& method, double speed) {
  const client::MethodSpec m = client::MethodByName(method, speed);
  std::vector<std::string> out{client::CheckpointKind(m)};
  if (m.bid.samples >= 2) out.push_back(WeakSource(m));
  return out;
}

nlohmann::json ResultSettings(const EvalConfig& c) {
  nlohmann::json checkpoints = nlohmann::json::object();
  for (const std::string& task : c.tasks)
    for (const std::string& method : c.methods)
      for (const std::string& source : CheckpointSources(method, c.speed)) {
        const std::string key = CheckpointName(task, source);
        if (!checkpoints.contains(key))
          checkpoints[key] = CheckpointDigest(CheckpointFor(c, task, source));
      }
  return {{"speed", c.speed},
          {"delay_s", c.delay_s},
          {"protocol", ToJson(c.protocol, c.guidance)},
          {"first_seed", c.first_seed},
          {"checkpoints", checkpoints}};
}

std::string SettingsPathFor(const std::string& results_path) {
  return std::filesystem::path(results_path).replace_extension(".settings.json").string();
}

nlohmann::json MergeResultSettings(const nlohmann::json& recorded, const nlohmann::json& now,
                                   const std::string& path) {
  const auto differs = [&](const std::string& what, const nlohmann::json& was,
                           const nlohmann::json& is) {
    SAIL_THROW(path << ": the results beside it were recorded with " << what << " " << was.dump()
                    << ", this run has " << is.dump()
                    << "; give this evaluation its own --out (or remove the old results)");
  };
  SAIL_THROW_UNLESS(
      recorded.is_object() && recorded.value("checkpoints", nlohmann::json::object()).is_object(),
      path << ": not a settings file (an object with speed, delay_s, first_seed "
              "and checkpoints)");
  for (const char* key : {"speed", "delay_s", "first_seed"}) {
    SAIL_THROW_UNLESS(recorded.contains(key),
                      path << ": no '" << key << "' (not a settings file?)");
    if (recorded.at(key) != now.at(key)) differs(key, recorded.at(key), now.at(key));
  }
  // Settings files from before protocols were recorded with fixed-delay.
  const nlohmann::json protocol =
      recorded.value("protocol", ToJson(FixedDelayProtocol(), GuidanceOverride{}));
  if (now.contains("protocol") && protocol != now.at("protocol"))
    differs("protocol", protocol, now.at("protocol"));
  nlohmann::json merged = recorded;
  if (now.contains("protocol")) merged["protocol"] = now.at("protocol");
  nlohmann::json& checkpoints = merged["checkpoints"];
  for (const auto& [name, digest] : now.at("checkpoints").items()) {
    if (!checkpoints.contains(name))
      checkpoints[name] = digest;
    else if (checkpoints.at(name) != digest)
      differs("checkpoint " + name + " digest", checkpoints.at(name), digest);
  }
  return merged;
}

std::string ToJsonLine(const EpisodeRecord& r) {
  nlohmann::json j{{"task", r.task},
                   {"method", r.method},
                   {"scenario", r.scenario},
                   {"trial", r.trial},
                   {"success", r.success},
                   {"time_s", r.time_s},
                   {"t_max_s", r.t_max_s},
                   {"guided_ratio", r.guided_ratio},
                   {"exhaustions", r.exhaustions},
                   {"con_m", r.con_m},
                   {"wed_m", r.wed_m},
                   {"sparc", r.sparc},
                   {"ldlj", r.ldlj}};
  return j.dump();
}

namespace {

// A field that may be missing (older files: 0) or null (NaN: JSON has no NaN).
double Number(const nlohmann::json& j, const char* key) {
  const auto it = j.find(key);
  if (it == j.end()) return 0.0;
  return it->is_null() ? std::numeric_limits<double>::quiet_NaN() : it->get<double>();
}

EpisodeRecord FromJson(const nlohmann::json& j) {
  EpisodeRecord r;
  r.task = j.at("task");
  r.method = j.at("method");
  r.scenario = j.at("scenario");
  r.trial = j.at("trial");
  r.success = j.at("success");
  r.time_s = j.at("time_s");
  r.t_max_s = j.at("t_max_s");
  r.guided_ratio = j.value("guided_ratio", 0.0);
  r.exhaustions = j.value("exhaustions", 0);
  r.con_m = Number(j, "con_m");
  r.wed_m = Number(j, "wed_m");
  r.sparc = Number(j, "sparc");
  r.ldlj = Number(j, "ldlj");
  // Records written before undefined smoothness was null have 0 for both:
  // no measured profile gives exactly 0.
  if (r.sparc == 0.0 && r.ldlj == 0.0) r.sparc = r.ldlj = std::numeric_limits<double>::quiet_NaN();
  return r;
}

}  // namespace

EpisodeRecord FromJsonLine(const std::string& line) {
  try {
    return FromJson(nlohmann::json::parse(line));
  } catch (const nlohmann::json::exception& e) {
    SAIL_THROW("not a result record (" << e.what() << "): " << line.substr(0, 200));
  }
}

namespace {

// Records of a results file, and the length of its complete lines: text
// after the last newline is an interrupted write.
std::vector<EpisodeRecord> ReadResults(const std::string& path, size_t* complete_bytes) {
  std::vector<EpisodeRecord> out;
  *complete_bytes = 0;
  std::ifstream in(path, std::ios::binary);
  if (!in) return out;
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  size_t at = 0;
  for (int n = 1;; ++n) {
    const size_t end = text.find('\n', at);
    if (end == std::string::npos) break;  // the rest, if any, was cut off
    const std::string line = text.substr(at, end - at);
    at = end + 1;
    if (line.empty()) continue;
    try {
      out.push_back(FromJson(nlohmann::json::parse(line)));
    } catch (const nlohmann::json::exception& e) {
      SAIL_THROW(path << ":" << n << ": not a result record (" << e.what() << ")");
    }
  }
  *complete_bytes = at;
  return out;
}

}  // namespace

std::vector<EpisodeRecord> LoadResults(const std::string& path) {
  size_t complete = 0;
  return ReadResults(path, &complete);
}

std::vector<EpisodeRecord> LoadResultsForAppending(const std::string& path) {
  size_t complete_bytes = 0;
  std::vector<EpisodeRecord> records = ReadResults(path, &complete_bytes);
  if (std::filesystem::exists(path) && std::filesystem::file_size(path) > complete_bytes)
    std::filesystem::resize_file(path, complete_bytes);
  return records;
}

double MeanDemoLength(const std::string& task, int n) {
  rollout::LocalEpisode ep(worlds::LoadWorldSpec(task), controller::TeleopGains());
  double sum = 0.0;
  int ok = 0;
  for (int k = 0; k < n; ++k) {
    const dataset::Demo d = rollout::CollectDemo(&ep, task, static_cast<uint64_t>(k), {});
    if (!d.success) continue;
    sum += d.timestamps_s.back();
    ++ok;
  }
  return ok ? sum / ok : std::nan("");
}

std::map<std::string, double> DemoLengths(const EvalConfig& c, const std::string& cache_path) {
  nlohmann::json cache = nlohmann::json::object();
  if (std::ifstream in(cache_path); in) {
    try {
      in >> cache;
    } catch (const nlohmann::json::exception&) {
      cache = nlohmann::json::object();  // unreadable: measured again
    }
  }
  std::map<std::string, double> out;
  bool changed = false;
  for (const std::string& task : c.tasks) {
    const auto it = cache.find(task);
    if (it != cache.end() && it->is_object() && it->value("demos", 0) == c.demo_length_samples &&
        it->contains("mean_s") && (*it)["mean_s"].is_number()) {
      out[task] = (*it)["mean_s"];
      continue;
    }
    out[task] = MeanDemoLength(task, c.demo_length_samples);
    cache[task] = {{"demos", c.demo_length_samples}, {"mean_s", out[task]}};
    changed = true;
  }
  if (changed) {
    std::ofstream f(cache_path);
    f << cache.dump(2) << "\n";
  }
  return out;
}

namespace {

using detail::Job;

// Films (task, method)'s first scenario and trial from an in-process run
// into <video_dir>/VideoName and its strip into <video_dir>/FilmStripName.
void FilmEpisode(const EvalConfig& c, const std::string& task, const std::string& method,
                 const std::string& video_dir) {
  const client::MethodSpec m = MethodFor(c.protocol, c.guidance, task, method, c.speed);
  rollout::LocalEpisode ep(worlds::LoadWorldSpec(task), controller::TeleopGains());
  const std::unique_ptr<policy::Policy> pi =
      policy::LoadPolicy(CheckpointFor(c, task, client::CheckpointKind(m)));
  client::PolicyRolloutOptions o = detail::OptionsFor(c, m, 0);
  std::unique_ptr<policy::Policy> weak;
  if (m.bid.samples >= 2) {
    weak = policy::LoadPolicy(CheckpointFor(c, task, WeakSource(m)));
    o.bid_weak = weak.get();
  }
  o.record = false;
  std::unique_ptr<Film> film;
  o.on_step = [&] {
    const server::SimWorld& w = ep.world();
    if (!film)
      film = std::make_unique<Film>(w, video_dir + "/" + VideoName(task, method),
                                    video_dir + "/" + FilmStripName(task, method));
    film->Capture(w);
  };
  client::RunPolicyEpisode(&ep, pi.get(), c.first_seed, o);
  if (film) film->WriteStrip();
}

}  // namespace

// Records of another setting in the results file are refused before
// anything is touched. Returns the settings to write: the recorded ones
// with this run's further checkpoints.
nlohmann::json CheckedSettings(const EvalConfig& c, const nlohmann::json& now) {
  const std::string path = SettingsPathFor(c.results_path);
  nlohmann::json settings = now;
  if (std::filesystem::exists(c.results_path) && std::filesystem::exists(path)) {
    std::ifstream in(path);
    nlohmann::json recorded;
    try {
      recorded = nlohmann::json::parse(in);
    } catch (const nlohmann::json::exception& e) {
      SAIL_THROW(path << ": not a settings file (" << e.what() << ")");
    }
    settings = MergeResultSettings(recorded, settings, path);
  }
  return settings;
}

// The settings file names every checkpoint used.
void WriteSettings(const EvalConfig& c, const nlohmann::json& settings) {
  const std::string path = SettingsPathFor(c.results_path);
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp);
    out << settings.dump(2) << "\n";
    SAIL_THROW_UNLESS(out.good(), "eval: cannot write " << tmp);
  }
  std::filesystem::rename(tmp, path);
}

void CheckEvaluation(const EvalConfig& c) {
  SAIL_THROW_UNLESS(!c.shared_memory || c.transport == Transport::kDds,
                    "eval: --shm is for the server/client pairs of --transport dds; in process "
                    "(--transport process) nothing goes over DDS");
  SAIL_THROW_UNLESS(!c.shared_memory || c.robot_security_dir.empty(),
                    "eval: --shm (or SAIL_DDS_SHM=1) and --robot-security do not go together "
                    "(shared memory passes DDS Security by)");
  for (const std::string& task : c.tasks)
    for (const std::string& method : c.methods) {
      const client::MethodSpec m = MethodFor(c.protocol, c.guidance, task, method, c.speed);
      const std::unique_ptr<policy::Policy> pi =
          policy::LoadPolicy(CheckpointFor(c, task, client::CheckpointKind(m)));
      try {
        client::CheckRolloutOptions(m, pi->config(), detail::OptionsFor(c, m, 0));
      } catch (const Error& e) {
        SAIL_THROW("eval: " << task << " / " << method << ": " << e.what());
      }
    }
}

std::vector<EpisodeRecord> RunEvaluation(const EvalConfig& c,
                                         const std::function<void(const EvalProgress&)>& progress,
                                         const std::string& video_dir) {
  SAIL_THROW_UNLESS(c.scenarios >= 1 && c.trials >= 1, "eval: needs scenarios and trials >= 1");
  SAIL_THROW_UNLESS(c.workers >= 0 && c.workers <= 16, "eval: workers must be in [0, 16]");
  // Before any worker starts (the channel's participant checks it again).
  SAIL_THROW_UNLESS(
      !c.remote || c.eval_security_dir.empty() || c.eval_domain <= protocol::kMaxSecuredDomainId,
      "eval: a secured evaluation channel needs --eval-domain <= " << protocol::kMaxSecuredDomainId
                                                                   << ", got " << c.eval_domain);
  const nlohmann::json now = ResultSettings(c);
  const nlohmann::json settings = CheckedSettings(c, now);
  CheckEvaluation(c);
  WriteSettings(c, settings);
  // This run's checkpoint digests by "<task>_<source>".
  const auto digests = now.at("checkpoints").get<std::map<std::string, std::string>>();
  // What earlier runs recorded; a cut-off last line is removed (that
  // episode runs again) so new records start on a line of their own.
  std::vector<EpisodeRecord> all = LoadResultsForAppending(c.results_path);
  std::set<std::string> done;
  for (const auto& r : all) done.insert(detail::KeyOf(r));
  std::vector<Job> pending;
  EvalProgress p;
  // The configured episodes, by key: the whole grid unless c.episodes says.
  std::set<std::string> configured;
  for (const EpisodeId& e : c.episodes.empty() ? GridEpisodes(c) : c.episodes) {
    configured.insert(detail::KeyOf(e));
    SAIL_THROW_UNLESS(
        std::find(c.tasks.begin(), c.tasks.end(), e.task) != c.tasks.end() &&
            std::find(c.methods.begin(), c.methods.end(), e.method) != c.methods.end() &&
            e.scenario >= 0 && e.scenario < c.scenarios && e.trial >= 0 && e.trial < c.trials,
        "eval: episode " << e.task << " / " << e.method << " scenario " << e.scenario << " trial "
                         << e.trial << " is not in the configured grid");
    ++p.total;
    if (done.count(detail::KeyOf(e)))
      ++p.done;
    else
      pending.push_back({e.task, e.method, e.scenario, e.trial});
  }
  if (progress) progress(p);
  std::ofstream out(c.results_path, std::ios::app);
  SAIL_THROW_UNLESS(out, "eval: cannot write " << c.results_path);

  // Local workers and remote ones (through the coordinator) take the next
  // pending episode; each record is written at once, so an interruption
  // loses at most the episodes in flight.
  SAIL_THROW_UNLESS(c.workers >= 1 || c.remote,
                    "eval: workers must be >= 1 without remote workers");
  detail::JobQueue queue(pending, [&](const EpisodeRecord& e) {
    out << ToJsonLine(e) << "\n" << std::flush;
    all.push_back(e);
    ++p.done;
    p.last = &all.back();
    if (progress) progress(p);
    p.last = nullptr;
  });
  const auto work = [&](int index) {
    try {
      detail::Worker worker(c, index);
      Job job;
      while (queue.Next(&job)) queue.Done(worker.Run(job));
    } catch (...) {
      queue.Fail(std::current_exception());
    }
  };
  const int workers = std::min<int>(c.workers, static_cast<int>(pending.size()));
  std::vector<std::thread> threads;
  if (c.remote && !pending.empty())
    threads.emplace_back([&] { detail::CoordinateRemoteWorkers(c, digests, &queue); });
  for (int w = 0; w < workers; ++w) threads.emplace_back(work, w);
  for (auto& t : threads) t.join();
  queue.Rethrow();

  // One video per (task, method), unless an earlier run made it.
  if (!video_dir.empty()) {
    std::filesystem::create_directories(video_dir);
    std::vector<std::pair<std::string, std::string>> films;
    for (const auto& task : c.tasks)
      for (const auto& method : c.methods)
        if (!std::filesystem::exists(video_dir + "/" + VideoName(task, method)))
          films.emplace_back(task, method);
    p.to_film = static_cast<int>(films.size());
    for (const auto& [task, method] : films) {
      FilmEpisode(c, task, method, video_dir);
      ++p.filmed;
      if (progress) progress(p);
    }
  }

  // Only the configured episodes, in a stable order.
  std::vector<EpisodeRecord> grid;
  for (const auto& r : all)
    if (configured.count(detail::KeyOf(r))) grid.push_back(r);
  std::sort(grid.begin(), grid.end(), [](const EpisodeRecord& a, const EpisodeRecord& b) {
    return std::tie(a.task, a.method, a.scenario, a.trial) <
           std::tie(b.task, b.method, b.scenario, b.trial);
  });
  return grid;
}

}  // namespace sail::eval
