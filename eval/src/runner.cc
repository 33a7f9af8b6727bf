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

#include "sail/common/check.h"
#include "sail/common/child_process.h"
#include "sail/common/data_paths.h"
#include "sail/rollout/dds_episode.h"
#include "sail/rollout/demos.h"
#include "sail/rollout/policy_rollout.h"
#include "sail/server/renderer.h"

namespace sail::eval {
namespace {

std::string Key(const std::string& task, const std::string& method, int scenario, int trial) {
  return task + "|" + method + "|" + std::to_string(scenario) + "|" + std::to_string(trial);
}

// The first arm's executed chunks, for CON and WED.
std::vector<TimedChunk> Chunks(const rollout::PolicyRolloutResult& r) {
  std::vector<TimedChunk> out;
  for (const rollout::ChunkRecord& c : r.chunks) {
    TimedChunk t;
    t.times_s = c.times_s;
    t.positions_m = c.actions.leftCols(3);
    t.t_switch_s = c.t_arrive_s;
    out.push_back(std::move(t));
  }
  return out;
}

// Smoothness of the first arm's tool speed over the episode.
void Smoothness(const rollout::PolicyRolloutResult& r, double fs_hz, EpisodeRecord* e) {
  if (r.tool_positions_m.size() < 4) return;
  Eigen::MatrixXd p(static_cast<Eigen::Index>(r.tool_positions_m.size()), 3);
  for (size_t k = 0; k < r.tool_positions_m.size(); ++k)
    p.row(static_cast<Eigen::Index>(k)) = r.tool_positions_m[k].head<3>().transpose();
  const Eigen::VectorXd v = SpeedProfile(p, fs_hz);
  if (v.maxCoeff() <= 0) return;
  e->sparc = Sparc(v, fs_hz, {4, 20.0, 0.05});
  e->ldlj = Ldlj(v, fs_hz);
}

// Films an episode at 20 frames per second of sim time from the first camera.
class Film {
 public:
  Film(const server::SimWorld& world, const std::string& path)
      : frames_(rollout::MakeFrameSource(world)),
        camera_(world.spec().cameras.at(0).name),
        path_(path) {}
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
  }

 private:
  std::unique_ptr<rollout::FrameSource> frames_;
  std::string camera_, path_;
  std::unique_ptr<server::VideoRecorder> video_;
  double next_s_ = 0.0;
};

}  // namespace

std::string WeakSource(const client::MethodSpec& m) { return m.action_source + "_weak"; }

std::string CheckpointFor(const EvalConfig& c, const std::string& task,
                          const std::string& action_source) {
  std::string root = c.policies_dir;
  if (!std::filesystem::exists(root)) root = DataPath(c.policies_dir);
  const std::string dir = root + "/" + task + "_" + action_source;
  SAIL_THROW_UNLESS(std::filesystem::exists(dir + "/policy.json"),
                    "no policy trained on "
                        << action_source << " actions for task '" << task << "' at " << dir
                        << " (train one with 'sail train', see policy/checkpoints/README.md)");
  return dir;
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
  r.sparc = j.value("sparc", 0.0);
  r.ldlj = j.value("ldlj", 0.0);
  return r;
}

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

struct Job {
  std::string task, method;
  int scenario = 0, trial = 0;
};

// How often a worker starts server and client afresh when it never hears
// from its live server.
constexpr int kConnectAttempts = 3;

int FirstDomain(const EvalConfig& c) {
  return c.first_domain >= 0 ? c.first_domain : 10 + static_cast<int>(::getpid() % 200);
}

// The record of one finished episode.
EpisodeRecord MakeRecord(const Job& j, const rollout::PolicyRolloutResult& r, double t_max_s,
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

rollout::PolicyRolloutOptions OptionsFor(const EvalConfig& c, const client::MethodSpec& m,
                                         int trial) {
  rollout::PolicyRolloutOptions o;
  o.method = m;
  o.inference_delay_s = c.delay_s;
  o.record = true;
  o.trial = static_cast<uint64_t>(trial);
  return o;
}

// One worker: its episodes (a served world per task over DDS, or a world in
// this process) and its own copy of every policy it needed so far.
class Worker {
 public:
  Worker(const EvalConfig& c, int index) : c_(c), index_(index) {
    if (c.transport == "process") return;
    SAIL_THROW_UNLESS(c.transport == "dds",
                      "eval: unknown transport '" << c.transport << "' (dds or process)");
    StartServer();
  }

  EpisodeRecord Run(const Job& j) {
    const client::MethodSpec m = client::MethodByName(j.method, c_.speed);
    policy::Policy* pi = PolicyFor(j.task, m.action_source);
    rollout::PolicyRolloutOptions o = OptionsFor(c_, m, j.trial);
    if (m.bid.samples >= 2) o.bid_weak = PolicyFor(j.task, WeakSource(m));
    for (int attempt = 1;; ++attempt) {
      rollout::RobotEpisode* ep = EpisodeFor(j.task);
      try {
        const rollout::PolicyRolloutResult r =
            rollout::RunPolicyEpisode(ep, pi, c_.first_seed + static_cast<uint64_t>(j.scenario), o);
        return MakeRecord(j, r, specs_.at(j.task).t_max_s, ep->control_dt_s());
      } catch (const Error& e) {
        if (server_ && !server_->running())
          SAIL_THROW("eval worker " << index_ << ": the server stopped (log " << server_->log_path()
                                    << "):\n"
                                    << server_->log());
        // A live server this client never heard from: start both afresh
        // (seen rarely under ASan: one worker's client receives nothing).
        const auto* dds = dynamic_cast<const rollout::DdsEpisode*>(ep);
        if (!dds || dds->connected() || attempt >= kConnectAttempts) throw;
        std::fprintf(stderr, "eval worker %d: %s; restarting its server and client (attempt %d)\n",
                     index_, e.what(), attempt + 1);
        Restart();
      }
    }
  }

 private:
  // Ends this worker's server and its client side, then starts them anew.
  void Restart() {
    episodes_.clear();
    participant_.reset();
    server_.reset();
    ++restarts_;
    StartServer();
  }

  // A lockstep server hosting every task's world, object poses at the
  // control rate, a watchdog that never fires on a slow inference.
  void StartServer() {
    const int domain = FirstDomain(c_) + index_;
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
    participant_ = std::make_unique<protocol::Participant>(dds);
  }

  const worlds::WorldSpec& Spec(const std::string& task) {
    auto it = specs_.find(task);
    if (it == specs_.end()) it = specs_.emplace(task, worlds::LoadWorldSpec(task)).first;
    return it->second;
  }

  rollout::RobotEpisode* EpisodeFor(const std::string& task) {
    auto& ep = episodes_[task];
    if (ep) return ep.get();
    if (server_) {
      // The server this worker started may be slow to come up (a loaded
      // machine, sanitizers): wait for it as long as it lives.
      rollout::DdsEpisodeConfig dc;
      dc.connect_timeout_s = c_.connect_timeout_s;
      dc.server_alive = [this] { return server_->running(); };
      ep = std::make_unique<rollout::DdsEpisode>(*participant_, Spec(task),
                                                 controller::TeleopGains(), dc);
    } else
      ep = std::make_unique<rollout::LocalEpisode>(Spec(task), controller::TeleopGains());
    return ep.get();
  }

  policy::Policy* PolicyFor(const std::string& task, const std::string& source) {
    auto& pi = policies_[task + "_" + source];
    if (!pi) pi = policy::LoadPolicy(CheckpointFor(c_, task, source));
    return pi.get();
  }

  const EvalConfig& c_;
  int index_;
  std::unique_ptr<ChildProcess> server_;
  std::unique_ptr<protocol::Participant> participant_;
  int restarts_ = 0;
  std::map<std::string, worlds::WorldSpec> specs_;
  std::map<std::string, std::unique_ptr<rollout::RobotEpisode>> episodes_;
  std::map<std::string, std::unique_ptr<policy::Policy>> policies_;
};

// Films (task, method)'s first scenario and trial from an in-process run.
void FilmEpisode(const EvalConfig& c, const std::string& task, const std::string& method,
                 const std::string& path) {
  const client::MethodSpec m = client::MethodByName(method, c.speed);
  rollout::LocalEpisode ep(worlds::LoadWorldSpec(task), controller::TeleopGains());
  const std::unique_ptr<policy::Policy> pi =
      policy::LoadPolicy(CheckpointFor(c, task, m.action_source));
  rollout::PolicyRolloutOptions o = OptionsFor(c, m, 0);
  std::unique_ptr<policy::Policy> weak;
  if (m.bid.samples >= 2) {
    weak = policy::LoadPolicy(CheckpointFor(c, task, WeakSource(m)));
    o.bid_weak = weak.get();
  }
  o.record = false;
  std::unique_ptr<Film> film;
  o.on_step = [&](const server::SimWorld& w) {
    if (!film) film = std::make_unique<Film>(w, path);
    film->Capture(w);
  };
  rollout::RunPolicyEpisode(&ep, pi.get(), c.first_seed, o);
}

}  // namespace

std::vector<EpisodeRecord> RunEvaluation(const EvalConfig& c,
                                         const std::function<void(const EvalProgress&)>& progress,
                                         const std::string& video_dir) {
  SAIL_THROW_UNLESS(c.scenarios >= 1 && c.trials >= 1, "eval: needs scenarios and trials >= 1");
  SAIL_THROW_UNLESS(c.workers >= 1 && c.workers <= 16, "eval: workers must be in [1, 16]");
  for (const auto& m : c.methods) client::MethodByName(m, c.speed);  // unknown names fail here
  // What earlier runs recorded; a cut-off last line is removed (that
  // episode runs again) so new records start on a line of their own.
  size_t complete_bytes = 0;
  std::vector<EpisodeRecord> all = ReadResults(c.results_path, &complete_bytes);
  if (std::filesystem::exists(c.results_path) &&
      std::filesystem::file_size(c.results_path) > complete_bytes)
    std::filesystem::resize_file(c.results_path, complete_bytes);
  std::set<std::string> done;
  for (const auto& r : all) done.insert(Key(r.task, r.method, r.scenario, r.trial));
  std::vector<Job> pending;
  EvalProgress p;
  for (const std::string& task : c.tasks)
    for (const std::string& method : c.methods)
      for (int s = 0; s < c.scenarios; ++s)
        for (int t = 0; t < c.trials; ++t) {
          ++p.total;
          if (done.count(Key(task, method, s, t)))
            ++p.done;
          else
            pending.push_back({task, method, s, t});
        }
  if (progress) progress(p);
  std::ofstream out(c.results_path, std::ios::app);
  SAIL_THROW_UNLESS(out, "eval: cannot write " << c.results_path);

  // Workers take the next pending episode; each record is written at once,
  // so an interruption loses at most the episodes in flight.
  std::mutex mu;
  size_t next = 0;
  std::exception_ptr failure;
  const auto work = [&](int index) {
    try {
      Worker worker(c, index);
      while (true) {
        Job job;
        {
          const std::lock_guard<std::mutex> lock(mu);
          if (next >= pending.size() || failure) return;
          job = pending[next++];
        }
        const EpisodeRecord e = worker.Run(job);
        const std::lock_guard<std::mutex> lock(mu);
        out << ToJsonLine(e) << "\n" << std::flush;
        all.push_back(e);
        ++p.done;
        p.last = &all.back();
        if (progress) progress(p);
        p.last = nullptr;
      }
    } catch (...) {
      const std::lock_guard<std::mutex> lock(mu);
      if (!failure) failure = std::current_exception();
    }
  };
  const int workers = std::min<int>(c.workers, static_cast<int>(pending.size()));
  std::vector<std::thread> threads;
  for (int w = 0; w < workers; ++w) threads.emplace_back(work, w);
  for (auto& t : threads) t.join();
  if (failure) std::rethrow_exception(failure);

  // One video per (task, method), unless an earlier run made it.
  if (!video_dir.empty()) {
    std::filesystem::create_directories(video_dir);
    std::vector<std::pair<std::string, std::string>> films;
    for (const auto& task : c.tasks)
      for (const auto& method : c.methods)
        if (!std::filesystem::exists(video_dir + "/" + task + "_" + method + ".mp4"))
          films.emplace_back(task, method);
    p.to_film = static_cast<int>(films.size());
    for (const auto& [task, method] : films) {
      FilmEpisode(c, task, method, video_dir + "/" + task + "_" + method + ".mp4");
      ++p.filmed;
      if (progress) progress(p);
    }
  }

  // Only the configured grid, in a stable order.
  std::vector<EpisodeRecord> grid;
  for (const auto& r : all)
    if (std::find(c.tasks.begin(), c.tasks.end(), r.task) != c.tasks.end() &&
        std::find(c.methods.begin(), c.methods.end(), r.method) != c.methods.end() &&
        r.scenario < c.scenarios && r.trial < c.trials)
      grid.push_back(r);
  std::sort(grid.begin(), grid.end(), [](const EpisodeRecord& a, const EpisodeRecord& b) {
    return std::tie(a.task, a.method, a.scenario, a.trial) <
           std::tie(b.task, b.method, b.scenario, b.trial);
  });
  return grid;
}

}  // namespace sail::eval
