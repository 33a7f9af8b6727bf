#include "sail/eval/protocol.h"

#include <algorithm>
#include <filesystem>

#include "sail/common/check.h"
#include "sail/common/data_paths.h"
#include "sail/common/strings.h"
#include "sail/common/yaml.h"
#include "sail/controller/osc.h"
#include "sail/worlds/demonstrator.h"

namespace sail::eval {
namespace {

TaskProtocol ParseTask(const YAML::Node& n, const std::string& file, const std::string& task) {
  yaml::CheckKeys(n,
                  {"speed", "sail_slow_speed", "sail_fast_speed", "sail_gains", "guidance_weight",
                   "teb_pos_m", "teb_ori_rad"},
                  file, "protocol task '" + task + "'");
  TaskProtocol t;
  t.speed = yaml::GetOr<double>(n, "speed", file, 0.0);
  t.sail_slow_speed = yaml::GetOr<double>(n, "sail_slow_speed", file, 0.0);
  t.sail_fast_speed = yaml::GetOr<double>(n, "sail_fast_speed", file, 0.0);
  const std::string gains = yaml::GetOr<std::string>(n, "sail_gains", file, "");
  t.guidance_weight = yaml::GetOr<double>(n, "guidance_weight", file, -1.0);
  t.teb_pos_m = yaml::GetOr<double>(n, "teb_pos_m", file, -1.0);
  t.teb_ori_rad = yaml::GetOr<double>(n, "teb_ori_rad", file, -1.0);
  const std::string where = yaml::Where(file, n) + ": task '" + task + "': ";
  SAIL_THROW_UNLESS(!n["speed"] || (t.speed > 0 && t.speed <= 1),
                    where << "speed must be in (0, 1] (c < 1 is faster), got " << t.speed);
  for (const auto& [key, c] : {std::pair<const char*, double>{"sail_slow_speed", t.sail_slow_speed},
                               {"sail_fast_speed", t.sail_fast_speed}})
    SAIL_THROW_UNLESS(!n[key] || (c > 0 && c <= 1),
                      where << key << " must be in (0, 1] (c < 1 is faster), got " << c);
  // SAIL's c of critical actions is never faster than the c of the others.
  const double c_slow = t.sail_slow_speed > 0 ? t.sail_slow_speed : 1.0;
  const double c_fast = t.sail_fast_speed > 0 ? t.sail_fast_speed : t.speed;
  SAIL_THROW_UNLESS(c_fast <= c_slow + 1e-12,
                    where << "SAIL's c_fast " << c_fast << " (sail_fast_speed, else speed) exceeds"
                          << " its c_slow " << c_slow << " (sail_slow_speed, else 1): critical"
                          << " actions would run faster than the others");
  if (!gains.empty()) {
    try {
      t.sail_gains = controller::GainsSetting::Parse(gains);
    } catch (const Error& e) {
      SAIL_THROW(where << "sail_gains: " << e.what());
    }
  }
  SAIL_THROW_UNLESS(!n["guidance_weight"] || t.guidance_weight >= 0,
                    where << "guidance_weight must be >= 0, got " << t.guidance_weight);
  SAIL_THROW_UNLESS(!n["teb_pos_m"] || t.teb_pos_m > 0,
                    where << "teb_pos_m must be > 0, got " << t.teb_pos_m);
  SAIL_THROW_UNLESS(!n["teb_ori_rad"] || t.teb_ori_rad > 0,
                    where << "teb_ori_rad must be > 0, got " << t.teb_ori_rad);
  return t;
}

}  // namespace

EvalProtocol FixedDelayProtocol() { return EvalProtocol{}; }

EvalProtocol LoadProtocol(const std::string& name_or_path) {
  SAIL_THROW_UNLESS(!name_or_path.empty(), "protocol: no name or file given");
  if (name_or_path == "fixed-delay") return FixedDelayProtocol();
  const bool is_path = name_or_path.find('/') != std::string::npos ||
                       std::filesystem::path(name_or_path).extension() == ".yaml";
  const std::string file =
      is_path ? name_or_path : DataPath("eval/protocols/" + name_or_path + ".yaml");
  SAIL_THROW_UNLESS(
      std::filesystem::is_regular_file(file),
      "protocol '" << name_or_path << "': no file " << file
                   << (is_path ? "" : " (known: fixed-delay, paper, or a .yaml path)"));
  const YAML::Node n = yaml::LoadFile(file, "evaluation protocol");
  yaml::CheckKeys(n,
                  {"name", "delay_actions", "action_steps", "latency_aware_baselines",
                   "tasks_required", "tasks"},
                  file, "protocol");
  EvalProtocol p;
  p.file = file;
  p.name = yaml::Get<std::string>(n, "name", file);
  p.delay_actions = yaml::GetOr<int>(n, "delay_actions", file, 0);
  p.action_steps = yaml::GetOr<int>(n, "action_steps", file, 8);
  p.latency_aware_baselines = yaml::GetOr<bool>(n, "latency_aware_baselines", file, false);
  p.tasks_required = yaml::GetOr<bool>(n, "tasks_required", file, false);
  SAIL_THROW_UNLESS(!p.name.empty(), yaml::Where(file, n) << ": protocol name is empty");
  SAIL_THROW_UNLESS(p.delay_actions >= 0 && p.delay_actions <= 64,
                    yaml::Where(file, n)
                        << ": delay_actions must be in [0, 64], got " << p.delay_actions);
  SAIL_THROW_UNLESS(p.action_steps >= 1 && p.action_steps <= 64,
                    yaml::Where(file, n)
                        << ": action_steps must be in [1, 64], got " << p.action_steps);
  if (const YAML::Node tasks = n["tasks"]) {
    SAIL_THROW_UNLESS(tasks.IsMap(), yaml::Where(file, tasks)
                                         << ": 'tasks' must map task names to their settings");
    const std::vector<std::string> known = worlds::DemonstratorTasks();
    for (const auto& entry : tasks) {
      const std::string task = yaml::KeyName(entry.first, file, "tasks");
      SAIL_THROW_UNLESS(std::find(known.begin(), known.end(), task) != known.end(),
                        yaml::Where(file, entry.first)
                            << ": unknown task '" << task << "' (known: " << Join(known) << ")");
      SAIL_THROW_UNLESS(!p.tasks.count(task), yaml::Where(file, entry.first)
                                                  << ": task '" << task << "' is given twice");
      SAIL_THROW_UNLESS(entry.second.IsMap(), yaml::Where(file, entry.second)
                                                  << ": task '" << task << "' must be a map");
      p.tasks[task] = ParseTask(entry.second, file, task);
    }
  }
  return p;
}

double SpeedFor(const EvalProtocol& protocol, const std::string& task, double speed) {
  const auto it = protocol.tasks.find(task);
  return it != protocol.tasks.end() && it->second.speed > 0 ? it->second.speed : speed;
}

client::MethodSpec MethodFor(const EvalProtocol& protocol, const GuidanceOverride& guidance,
                             const std::string& task, const std::string& method, double speed) {
  const auto it = protocol.tasks.find(task);
  SAIL_THROW_UNLESS(!protocol.tasks_required || it != protocol.tasks.end(),
                    "protocol '" << protocol.name << "' has no settings for task '" << task << "' ("
                                 << (protocol.file.empty() ? "built in" : protocol.file)
                                 << " lists the paper's simulated tasks only)");
  client::MethodSpec m = client::MethodByName(method, SpeedFor(protocol, task, speed));
  // Temporal ensembling predicts a chunk every step (ACT): the protocol's
  // receding horizon is for the methods that execute a chunk's actions.
  if (m.ensemble_m < 0) m.action_steps = protocol.action_steps;
  if (protocol.latency_aware_baselines) m.placement = client::ChunkPlacement::kLatencyAware;
  const bool guided = m.guidance.weight > 0;
  if (it != protocol.tasks.end()) {
    const TaskProtocol& t = it->second;
    if (t.sail_gains && m.gains.high_gain()) m.gains = *t.sail_gains;  // SAIL's high-gain methods
    if (m.speed.source != client::CriticalSource::kNone) {             // adaptive speed
      if (t.sail_slow_speed > 0) m.speed.c_slow = t.sail_slow_speed;
      if (t.sail_fast_speed > 0) m.speed.c_fast = t.sail_fast_speed;
      // The evaluation's --speed may be c_fast here, after the file was checked.
      SAIL_THROW_UNLESS(m.speed.c_fast <= m.speed.c_slow + 1e-12,
                        "protocol '" << protocol.name << "', task '" << task << "', method '"
                                     << method << "': c_fast " << m.speed.c_fast
                                     << " exceeds c_slow " << m.speed.c_slow
                                     << " (sail_slow_speed); give a --speed of at most that");
    }
    if (guided && t.guidance_weight >= 0) m.guidance.weight = t.guidance_weight;
    if (t.teb_pos_m > 0) m.guidance.max_pos_m = t.teb_pos_m;
    if (t.teb_ori_rad > 0) m.guidance.max_rot_rad = t.teb_ori_rad;
  }
  if (guided && guidance.weight >= 0) m.guidance.weight = guidance.weight;
  if (guidance.teb_pos_m > 0) m.guidance.max_pos_m = guidance.teb_pos_m;
  if (guidance.teb_ori_rad > 0) m.guidance.max_rot_rad = guidance.teb_ori_rad;
  return m;
}

EvalProtocol ProtocolFromJson(const nlohmann::json& j, GuidanceOverride* guidance) {
  EvalProtocol p;
  try {
    p.name = j.at("name");
    p.delay_actions = j.at("delay_actions");
    p.action_steps = j.at("action_steps");
    p.latency_aware_baselines = j.at("latency_aware_baselines");
    for (const auto& [name, t] : j.at("tasks").items()) {
      TaskProtocol& task = p.tasks[name];
      task.speed = t.at("speed");
      task.sail_slow_speed = t.value("sail_slow_speed", 0.0);
      task.sail_fast_speed = t.value("sail_fast_speed", 0.0);
      const std::string gains = t.at("sail_gains");
      try {
        if (!gains.empty()) task.sail_gains = controller::GainsSetting::Parse(gains);
      } catch (const Error& e) {
        SAIL_THROW("not an evaluation protocol (task '" << name << "': " << e.what() << ")");
      }
      task.guidance_weight = t.at("guidance_weight");
      task.teb_pos_m = t.at("teb_pos_m");
      task.teb_ori_rad = t.at("teb_ori_rad");
    }
    *guidance = GuidanceOverride{};
    if (j.contains("guidance")) {
      const nlohmann::json& g = j.at("guidance");
      *guidance = {g.at("weight"), g.at("teb_pos_m"), g.at("teb_ori_rad")};
    }
  } catch (const nlohmann::json::exception& e) {
    SAIL_THROW("not an evaluation protocol (" << e.what() << "): " << j.dump().substr(0, 200));
  }
  p.tasks_required = false;  // already checked where the protocol was loaded
  return p;
}

nlohmann::json ToJson(const EvalProtocol& protocol, const GuidanceOverride& guidance) {
  nlohmann::json tasks = nlohmann::json::object();
  for (const auto& [name, t] : protocol.tasks) {
    nlohmann::json& task = tasks[name];
    task = {{"speed", t.speed},
            {"sail_gains", t.sail_gains ? t.sail_gains->name : ""},
            {"guidance_weight", t.guidance_weight},
            {"teb_pos_m", t.teb_pos_m},
            {"teb_ori_rad", t.teb_ori_rad}};
    // Written only when set, so results recorded before these fields
    // existed still match the same protocol.
    if (t.sail_slow_speed > 0) task["sail_slow_speed"] = t.sail_slow_speed;
    if (t.sail_fast_speed > 0) task["sail_fast_speed"] = t.sail_fast_speed;
  }
  nlohmann::json j{{"name", protocol.name},
                   {"delay_actions", protocol.delay_actions},
                   {"action_steps", protocol.action_steps},
                   {"latency_aware_baselines", protocol.latency_aware_baselines},
                   {"tasks", tasks}};
  if (!guidance.empty())
    j["guidance"] = {{"weight", guidance.weight},
                     {"teb_pos_m", guidance.teb_pos_m},
                     {"teb_ori_rad", guidance.teb_ori_rad}};
  return j;
}

}  // namespace sail::eval
