// `sail collect`, `sail dataset info`, `sail replay`: scripted demonstrations
// into robomimic-layout HDF5 datasets, and their open-loop replay at a speed
// factor and controller gain.
#include <array>
#include <atomic>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>
#include <utility>

#include "cli/commands.h"
#include "cli/enum_option.h"
#include "sail/common/check.h"
#include "sail/common/progress.h"
#include "sail/common/strings.h"
#include "sail/dataset/dataset.h"
#include "sail/rollout/demos.h"
#include "sail/server/image_io.h"

namespace sail::cli {
// Which poses `sail replay --target` has the controller track.
enum class ReplayTargets { kCommanded, kReached, kBoth };
}  // namespace sail::cli

namespace sail {
template <>
struct EnumNames<cli::ReplayTargets> {
  static constexpr const char* kWhat = "--target";
  static constexpr std::array<std::pair<cli::ReplayTargets, const char*>, 3> kNames = {
      {{cli::ReplayTargets::kCommanded, "commanded"},
       {cli::ReplayTargets::kReached, "reached"},
       {cli::ReplayTargets::kBoth, "both"}}};
};
}  // namespace sail

namespace sail::cli {
namespace {

std::atomic<bool> g_interrupted{false};
void OnInterrupt(int) { g_interrupted = true; }

// ------------------------------------------------------------ collect

struct CollectOptions {
  std::string task = "lift";
  std::string world;  // default: the task's world
  int demos = 10;
  uint64_t first_seed = 0;
  std::vector<std::string> cameras;
  std::string out;
  bool keep_failed = false;
  int max_attempts = 0;  // default: 2 x demos + 10
  std::string video;
  double record_after_success_s = 0.0;
};

void RunCollect(const CollectOptions& o) {
  SAIL_THROW_UNLESS(o.demos > 0, "--demos must be positive");
  // A dataset is never overwritten: writing starts by truncating the file,
  // and the demos in it may have taken hours.
  SAIL_THROW_UNLESS(!std::filesystem::exists(o.out),
                    "collect: '" << o.out
                                 << "' already exists; sail collect does not overwrite a dataset. "
                                    "Remove it, or write to another --out (to add demos, collect "
                                    "them with --seed past the last seed used and join the files "
                                    "with sail dataset merge)");
  rollout::LocalEpisode episode(worlds::LoadWorldSpec(o.world.empty() ? o.task : o.world),
                                controller::TeleopGains());
  rollout::CollectOptions copts;
  copts.cameras = o.cameras;
  copts.record_after_success_s = o.record_after_success_s;
  std::unique_ptr<rollout::FrameSource> frames;
  if (!o.cameras.empty() || !o.video.empty()) frames = rollout::MakeFrameSource(episode.world());
  if (const auto parent = std::filesystem::path(o.out).parent_path(); !parent.empty())
    std::filesystem::create_directories(parent);
  dataset::DatasetWriter writer(o.out, rollout::EnvArgsJson(episode.world(), o.task, copts));
  // Ctrl-C finishes cleanly: the file keeps every demo written so far.
  std::signal(SIGINT, OnInterrupt);
  std::signal(SIGTERM, OnInterrupt);
  const int max_attempts = o.max_attempts > 0 ? o.max_attempts : 2 * o.demos + 10;
  ProgressBar bar("collect " + o.task, o.demos, std::max(1, o.demos / 20));
  int attempts = 0, successes = 0;
  double sim_s = 0.0;
  while (writer.demos() < o.demos && attempts < max_attempts && !g_interrupted) {
    const uint64_t seed = o.first_seed + static_cast<uint64_t>(attempts++);
    const dataset::Demo demo = rollout::CollectDemo(&episode, o.task, seed, copts, frames.get());
    sim_s += demo.timestamps_s.back();
    successes += demo.success ? 1 : 0;
    if (g_interrupted) break;  // a demo cut short by the interrupt is not written
    if (demo.success || o.keep_failed) writer.Append(demo);
    char status[128];
    std::snprintf(status, sizeof status, "success %d/%d attempts, %.1f s sim per demo", successes,
                  attempts, sim_s / attempts);
    bar.Update(writer.demos(), status);
  }
  bar.Finish();
  writer.Close();
  std::printf("%s: %d demos (%lld samples) -> %s; scripted success %d/%d (%.1f%%)%s\n",
              o.task.c_str(), writer.demos(), writer.total_samples(), o.out.c_str(), successes,
              attempts, 100.0 * successes / std::max(1, attempts),
              g_interrupted ? "; interrupted" : "");
  if (!o.video.empty()) {
    // One more run of the first seed, filmed from the world's first camera.
    const std::string camera = episode.world().spec().cameras.at(0).name;
    rollout::CollectOptions filmed;
    filmed.cameras = {camera};
    const dataset::Demo d =
        rollout::CollectDemo(&episode, o.task, o.first_seed, filmed, frames.get());
    const dataset::ImageStack& s = d.images.at(camera);
    server::VideoRecorder video(o.video, s.width_px, s.height_px, 1.0 / rollout::kDemoPeriodS);
    server::CameraImage frame;
    frame.width_px = s.width_px;
    frame.height_px = s.height_px;
    const size_t bytes = static_cast<size_t>(s.width_px * s.height_px * 3);
    for (int f = 0; f < s.frames(); ++f) {
      frame.rgb.assign(s.rgb.begin() + static_cast<long>(f * bytes),
                       s.rgb.begin() + static_cast<long>((f + 1) * bytes));
      video.Add(frame);
    }
    std::printf("video of seed %llu (%s) -> %s\n", static_cast<unsigned long long>(o.first_seed),
                d.success ? "success" : "failure", o.video.c_str());
  }
  SAIL_THROW_UNLESS(!g_interrupted || writer.demos() > 0, "interrupted before the first demo");
}

// ------------------------------------------------------------ dataset info

void RunInfo(const std::string& path) {
  dataset::DatasetReader r(path);
  const dataset::DatasetReader::Origin origin = r.origin();
  std::printf("dataset %s\n", path.c_str());
  std::printf("  task %s, world %s, %zu demos, %lld samples\n",
              origin.task.empty() ? "?" : origin.task.c_str(),
              origin.world.empty() ? "?" : origin.world.c_str(), r.demo_names().size(),
              r.total_samples());
  if (r.demo_names().empty()) return;
  double min_s = 1e9, max_s = 0, sum_s = 0;
  int successes = 0;
  for (const auto& name : r.demo_names()) {
    const dataset::Demo d = r.Read(name);
    const double len = d.timestamps_s.back() - d.timestamps_s.front() + rollout::kDemoPeriodS;
    min_s = std::min(min_s, len), max_s = std::max(max_s, len), sum_s += len;
    successes += d.success;
  }
  const size_t n = r.demo_names().size();
  std::printf("  demo length %.2f s mean, %.2f .. %.2f s; %d/%zu successful\n", sum_s / n, min_s,
              max_s, successes, n);
  const dataset::Demo first = r.Read(r.demo_names().front());
  std::printf("  actions (%ld) and actions_reached (%ld) per sample\n", first.actions.cols(),
              first.actions_reached.cols());
  std::printf("  obs of %s:\n", r.demo_names().front().c_str());
  for (const auto& key : r.ObsKeys(r.demo_names().front())) {
    const auto it = first.obs.find(key);
    if (it != first.obs.end())
      std::printf("    %-22s (%ld)\n", key.c_str(), it->second.cols());
    else
      std::printf("    %-22s image\n", key.c_str());
  }
}

// Prints one array of one demo as CSV (actions, actions_reached, timestamps_s or obs/<key>).
void RunDump(const std::string& path, const std::string& demo, const std::string& key, int every) {
  dataset::DatasetReader r(path);
  const dataset::Demo d = r.Read(demo);
  const dataset::RowMatrix* m = nullptr;
  dataset::RowMatrix t;
  if (key == "actions") {
    m = &d.actions;
  } else if (key == "actions_reached") {
    m = &d.actions_reached;
  } else if (key == "timestamps_s") {
    t = Eigen::Map<const dataset::RowMatrix>(d.timestamps_s.data(), d.num_samples(), 1);
    m = &t;
  } else {
    const std::string k = key.rfind("obs/", 0) == 0 ? key.substr(4) : key;
    const auto it = d.obs.find(k);
    SAIL_THROW_UNLESS(it != d.obs.end(), "dataset '" << path << "' " << demo
                                                     << ": no low-dimensional array '" << key
                                                     << "' (see 'sail dataset info')");
    m = &it->second;
  }
  for (Eigen::Index row = 0; row < m->rows(); row += std::max(1, every)) {
    std::printf("%.3f", d.timestamps_s[static_cast<size_t>(row)]);
    for (Eigen::Index c = 0; c < m->cols(); ++c) std::printf(",%.5g", (*m)(row, c));
    std::printf("\n");
  }
}

// ------------------------------------------------------------ replay

struct ReplayOptions {
  std::string dataset;
  ReplayTargets target = ReplayTargets::kReached;
  std::vector<double> speeds = {1.0};
  std::vector<double> gains_kp = {150.0};
  double damping = 1.0;
  int demos = 0;  // 0: all
  std::string csv;
};

void RunReplay(const ReplayOptions& o) {
  dataset::DatasetReader r(o.dataset);
  const dataset::DatasetReader::Origin origin = r.origin();
  SAIL_THROW_UNLESS(!origin.world.empty(),
                    "dataset '" << o.dataset << "': env_args names no world (env_kwargs.world)");
  // The world file the demos were collected in (a world of one's own), else,
  // where this host lacks it, the built-in world of its name.
  std::string world = origin.world;
  if (!origin.world_file.empty() && std::filesystem::exists(origin.world_file)) {
    world = origin.world_file;
  } else if (!origin.world_file.empty()) {
    std::fprintf(stderr,
                 "replay: the dataset's world file '%s' is not on this host; replaying in the "
                 "built-in world '%s'\n",
                 origin.world_file.c_str(), origin.world.c_str());
  }
  rollout::LocalEpisode episode(worlds::LoadWorldSpec(world), controller::TeleopGains());
  std::vector<std::string> names = r.demo_names();
  if (o.demos > 0 && static_cast<size_t>(o.demos) < names.size())
    names.resize(static_cast<size_t>(o.demos));
  SAIL_THROW_UNLESS(!names.empty(), "dataset '" << o.dataset << "' has no demos");
  std::vector<dataset::Demo> demos;
  for (const auto& n : names) demos.push_back(r.Read(n));
  std::vector<rollout::ReplayTarget> targets;
  if (o.target != ReplayTargets::kReached) targets.push_back(rollout::ReplayTarget::kCommanded);
  if (o.target != ReplayTargets::kCommanded) targets.push_back(rollout::ReplayTarget::kReached);

  FILE* csv = o.csv.empty() ? nullptr : std::fopen(o.csv.c_str(), "w");
  SAIL_THROW_UNLESS(o.csv.empty() || csv, "cannot write '" << o.csv << "'");
  if (csv) std::fprintf(csv, "target,speed,kp,demos,success_rate,rms_tracking_m\n");
  const long long total =
      static_cast<long long>(targets.size() * o.speeds.size() * o.gains_kp.size() * demos.size());
  ProgressBar bar("replay", total, std::max<long long>(1, total / 20));
  long long done = 0;
  std::printf("%-10s %6s %7s %8s %10s\n", "target", "speed", "kp", "success", "rms_mm");
  for (const auto t : targets) {
    for (double kp : o.gains_kp) {
      for (double c : o.speeds) {
        int ok = 0;
        double rms = 0;
        for (const auto& d : demos) {
          const rollout::ReplayResult res = rollout::ReplayDemo(
              &episode, d, t, c, controller::OscGains::FromStiffness(kp, kp, o.damping));
          ok += res.success;
          rms += res.rms_tracking_m;
          bar.Update(++done);
          SAIL_THROW_UNLESS(!g_interrupted, "interrupted");
        }
        const char* name = t == rollout::ReplayTarget::kCommanded ? "commanded" : "reached";
        const double rate = static_cast<double>(ok) / static_cast<double>(demos.size());
        std::printf("%-10s %6.2f %7.0f %7.0f%% %10.2f\n", name, c, kp, 100 * rate,
                    1000 * rms / static_cast<double>(demos.size()));
        if (csv)
          std::fprintf(csv, "%s,%g,%g,%zu,%g,%g\n", name, c, kp, demos.size(), rate,
                       rms / static_cast<double>(demos.size()));
      }
    }
  }
  bar.Finish();
  if (csv) std::fclose(csv);
}

}  // namespace

void RegisterDemoCommands(CLI::App& app) {
  auto collect_opts = std::make_shared<CollectOptions>();
  CLI::App* collect = app.add_subcommand(
      "collect",
      "Record scripted teleoperation demos of a task (20 Hz, low-gain controller) into a "
      "robomimic-layout HDF5 file; only successful demos are kept unless --keep-failed. Ctrl-C "
      "stops after the demos already written, leaving a valid file.");
  collect->add_option("--task", collect_opts->task, "task: " + Join(worlds::DemonstratorTasks()))
      ->capture_default_str();
  collect->add_option("--world", collect_opts->world, "world file (default: the task's world)");
  collect->add_option("--demos", collect_opts->demos, "successful demos to write")
      ->capture_default_str();
  collect
      ->add_option("--seed", collect_opts->first_seed,
                   "seed of the first attempt; attempt k uses seed + k")
      ->capture_default_str();
  collect->add_option("--cameras", collect_opts->cameras,
                      "cameras to record at 20 Hz (obs/<camera>_image)");
  collect->add_option("--out", collect_opts->out, "output .hdf5 file (must not exist)")->required();
  collect->add_flag("--keep-failed", collect_opts->keep_failed,
                    "also write failed demos (success = 0)");
  collect->add_option("--max-attempts", collect_opts->max_attempts,
                      "give up after this many attempts (default 2 x demos + 10)");
  collect->add_option("--video", collect_opts->video,
                      "also film the first seed from the world's first camera (.avi/.mp4)");
  collect
      ->add_option("--record-after-success", collect_opts->record_after_success_s,
                   "s: once the task succeeds, go on recording the operator this long or until "
                   "its script ends (the lift held, the hand withdrawn), instead of ending the "
                   "demo mid-motion at success")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  collect->callback([collect_opts] { RunCollect(*collect_opts); });

  CLI::App* data = app.add_subcommand("dataset", "Inspect and merge demonstration datasets.");
  data->require_subcommand(1);
  auto info_path = std::make_shared<std::string>();
  CLI::App* info = data->add_subcommand("info", "Summarise a dataset: task, demos, lengths, keys.");
  info->add_option("file", *info_path, "dataset .hdf5")->required();
  info->callback([info_path] { RunInfo(*info_path); });

  struct MergeArgs {
    std::vector<std::string> inputs;
    std::string out;
  };
  auto merge_args = std::make_shared<MergeArgs>();
  CLI::App* merge = data->add_subcommand(
      "merge",
      "Write the demos of several datasets of one task and set-up, in order, to a new dataset "
      "(collections run side by side on disjoint seeds, or added later with --seed). Refuses "
      "files whose env_args differ other than in world_file, demos whose observation keys, "
      "widths, frame sizes or action width differ from the first demo's (merge before sail "
      "label), and any seed that appears twice. Written to <out>.merging and renamed when "
      "complete: a refused or interrupted merge leaves no <out>.");
  merge->add_option("files", merge_args->inputs, "datasets .hdf5 (two or more)")->required();
  merge->add_option("--out", merge_args->out, "output .hdf5 file (must not exist)")->required();
  merge->callback([merge_args] {
    const dataset::MergeSummary m = dataset::MergeDatasets(merge_args->inputs, merge_args->out);
    std::printf("%s: %d demos, %lld samples from %zu files\n", merge_args->out.c_str(), m.demos,
                m.total_samples, merge_args->inputs.size());
  });

  struct DumpArgs {
    std::string path, demo = "demo_0", key = "actions";
    int every = 1;
  };
  auto dump_args = std::make_shared<DumpArgs>();
  CLI::App* dump = data->add_subcommand(
      "dump", "Print one array of one demo as CSV rows 'timestamp,values...'.");
  dump->add_option("file", dump_args->path, "dataset .hdf5")->required();
  dump->add_option("--demo", dump_args->demo, "demo group")->capture_default_str();
  dump->add_option("--key", dump_args->key, "actions, actions_reached, timestamps_s or obs/<key>")
      ->capture_default_str();
  dump->add_option("--every", dump_args->every, "print every N-th row")->capture_default_str();
  dump->callback(
      [dump_args] { RunDump(dump_args->path, dump_args->demo, dump_args->key, dump_args->every); });

  auto replay_opts = std::make_shared<ReplayOptions>();
  CLI::App* replay = app.add_subcommand(
      "replay",
      "Replay demos open loop (spline with feed-forward through the recorded commanded or reached "
      "poses) at speed factors and controller gains, from each demo's seed, and report the success "
      "rate (the paper's demo-replay experiment).");
  replay->add_option("--dataset", replay_opts->dataset, "dataset .hdf5")->required();
  AddEnumOption(replay, "--target", &replay_opts->target,
                "which poses the controller tracks: the demos' commanded ones, the reached ones, "
                "or both in turn");
  replay
      ->add_option("--speed", replay_opts->speeds,
                   "speed factors c (intervals scale by c; 0.5 is twice as fast)")
      ->capture_default_str();
  replay
      ->add_option("--gain", replay_opts->gains_kp,
                   "OSC stiffness Kp (position and rotation, 1/s^2)")
      ->capture_default_str();
  replay->add_option("--damping", replay_opts->damping, "damping ratio")->capture_default_str();
  replay->add_option("--demos", replay_opts->demos, "replay the first N demos (0: all)")
      ->capture_default_str();
  replay->add_option("--csv", replay_opts->csv, "also write the table as CSV");
  replay->callback([replay_opts] {
    std::signal(SIGINT, OnInterrupt);
    RunReplay(*replay_opts);
  });
}

}  // namespace sail::cli
