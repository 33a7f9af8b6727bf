#include "sail/eval/runner.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <set>

#include <nlohmann/json.hpp>

#include "sail/common/check.h"
#include "sail/common/data_paths.h"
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

std::string CheckpointFor(const EvalConfig& c, const std::string& task,
                          const std::string& action_source) {
  std::string root = c.policies_dir;
  if (!std::filesystem::exists(root)) root = DataPath(c.policies_dir);
  const std::string dir = root + "/" + task + "_" + action_source;
  SAIL_THROW_UNLESS(std::filesystem::exists(dir + "/policy.json"),
                    "no " << action_source << "-pose policy for task '" << task << "' at " << dir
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

std::vector<EpisodeRecord> LoadResults(const std::string& path) {
  std::vector<EpisodeRecord> out;
  std::ifstream in(path);
  if (!in) return out;
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    if (line.empty()) continue;
    const bool last = in.peek() == EOF;
    try {
      const nlohmann::json j = nlohmann::json::parse(line);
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
      r.con_m = j.value("con_m", 0.0);
      r.wed_m = j.value("wed_m", 0.0);
      r.sparc = j.value("sparc", 0.0);
      r.ldlj = j.value("ldlj", 0.0);
      out.push_back(std::move(r));
    } catch (const nlohmann::json::exception& e) {
      if (last) break;  // an interrupted write: that episode runs again
      SAIL_THROW(path << ":" << n << ": not a result record (" << e.what() << ")");
    }
  }
  return out;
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

std::vector<EpisodeRecord> RunEvaluation(const EvalConfig& c,
                                         const std::function<void(const EvalProgress&)>& progress,
                                         const std::string& video_dir) {
  SAIL_THROW_UNLESS(c.scenarios >= 1 && c.trials >= 1, "eval: needs scenarios and trials >= 1");
  std::vector<EpisodeRecord> all = LoadResults(c.results_path);
  std::set<std::string> done;
  for (const auto& r : all) done.insert(Key(r.task, r.method, r.scenario, r.trial));
  std::ofstream out(c.results_path, std::ios::app);
  SAIL_THROW_UNLESS(out, "eval: cannot write " << c.results_path);
  EvalProgress p;
  p.total = static_cast<int>(c.tasks.size() * c.methods.size()) * c.scenarios * c.trials;
  for (const std::string& task : c.tasks) {
    rollout::LocalEpisode ep(worlds::LoadWorldSpec(task), controller::TeleopGains());
    for (const std::string& name : c.methods) {
      const client::MethodSpec method = client::MethodByName(name, c.speed);
      std::unique_ptr<policy::Policy> policy;  // loaded when an episode needs it
      bool filmed = video_dir.empty();
      for (int s = 0; s < c.scenarios; ++s)
        for (int t = 0; t < c.trials; ++t) {
          ++p.done;
          if (done.count(Key(task, name, s, t))) {
            p.last = nullptr;
            if (progress) progress(p);
            continue;
          }
          if (!policy) policy = policy::LoadPolicy(CheckpointFor(c, task, method.action_source));
          rollout::PolicyRolloutOptions o;
          o.method = method;
          o.inference_delay_s = c.delay_s;
          o.record = true;
          o.trial = static_cast<uint64_t>(t);
          std::unique_ptr<Film> film;
          if (!filmed) {
            std::filesystem::create_directories(video_dir);
            film = std::make_unique<Film>(ep.world(), video_dir + "/" + task + "_" + name + ".mp4");
            o.on_step = [&](const server::SimWorld& w) { film->Capture(w); };
            filmed = true;
          }
          const rollout::PolicyRolloutResult r = rollout::RunPolicyEpisode(
              &ep, policy.get(), c.first_seed + static_cast<uint64_t>(s), o);
          EpisodeRecord e;
          e.task = task;
          e.method = name;
          e.scenario = s;
          e.trial = t;
          e.success = r.success;
          e.time_s = r.time_s;
          e.t_max_s = ep.world().spec().t_max_s;
          e.guided_ratio = r.guided_ratio();
          e.exhaustions = r.schedule.exhaustions;
          const std::vector<TimedChunk> chunks = Chunks(r);
          e.con_m = Consistency(chunks);
          e.wed_m = WeightedEuclideanDistance(chunks);
          Smoothness(r, 1.0 / ep.control_dt_s(), &e);
          // Recorded at once: an interruption loses at most this episode.
          out << ToJsonLine(e) << "\n" << std::flush;
          all.push_back(e);
          p.last = &all.back();
          if (progress) progress(p);
        }
    }
  }
  // Only the configured grid, in a stable order.
  std::vector<EpisodeRecord> grid;
  for (const auto& r : all)
    if (std::find(c.tasks.begin(), c.tasks.end(), r.task) != c.tasks.end() &&
        std::find(c.methods.begin(), c.methods.end(), r.method) != c.methods.end() &&
        r.scenario < c.scenarios && r.trial < c.trials)
      grid.push_back(r);
  return grid;
}

}  // namespace sail::eval
