#include "sail/common/latency.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "sail/common/strings.h"
#include "sail/common/yaml.h"

namespace sail {

void ValidateLatencySpec(const LatencySpec& s, const std::string& stream) {
  const std::string where = "latency of stream '" + stream + "'";
  SAIL_THROW_UNLESS(std::isfinite(s.fixed_s) && s.fixed_s >= 0 && s.fixed_s <= kMaxLatency_s,
                    where << ": fixed delay must be in [0, 60] s, got " << s.fixed_s);
  SAIL_THROW_UNLESS(std::isfinite(s.jitter_s) && s.jitter_s >= 0 && s.jitter_s <= kMaxLatency_s,
                    where << ": jitter must be in [0, 60] s, got " << s.jitter_s);
  SAIL_THROW_UNLESS(
      s.burst_length >= 0 && s.burst_length <= 1000000,
      where << ": burst length must be in [0, 1000000] samples, got " << s.burst_length);
  SAIL_THROW_UNLESS(s.drop_probability >= 0 && s.drop_probability <= 1,
                    where << ": drop probability must be in [0, 1], got " << s.drop_probability);
  SAIL_THROW_UNLESS(s.burst_probability >= 0 && s.burst_probability <= 1,
                    where << ": burst probability must be in [0, 1], got " << s.burst_probability);
  SAIL_THROW_UNLESS(s.burst_probability == 0 || s.burst_length > 0,
                    where << ": a burst probability needs a positive burst length");
  if (s.jitter == LatencySpec::Jitter::kHistogram) {
    SAIL_THROW_UNLESS(!s.histogram_s.empty(), where << ": the histogram has no samples");
    for (double v : s.histogram_s)
      SAIL_THROW_UNLESS(std::isfinite(v) && v >= 0 && v <= kMaxLatency_s,
                        where << ": histogram latencies must be in [0, 60] s, got " << v);
  }
}

std::vector<double> LoadLatencyHistogram(const std::string& path) {
  std::ifstream in(path);
  SAIL_THROW_UNLESS(in.good(), "latency histogram '" << path << "' cannot be read");
  std::vector<double> samples;
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    const auto hash = line.find('#');
    if (hash != std::string::npos) line = line.substr(0, hash);
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    SAIL_THROW_UNLESS(samples.size() < 1000000,
                      "latency histogram '" << path << "' has more than 1 000 000 samples");
    try {
      size_t used = 0;
      samples.push_back(std::stod(line, &used));
      SAIL_THROW_UNLESS(line.find_first_not_of(" \t\r", used) == std::string::npos, "");
    } catch (const std::exception&) {
      SAIL_THROW("latency histogram '" << path << "', line " << number << ": '" << line
                                       << "' is not a number");
    }
    const double v = samples.back();
    SAIL_THROW_UNLESS(std::isfinite(v) && v >= 0 && v <= kMaxLatency_s,
                      "latency histogram '" << path << "', line " << number << ": " << line
                                            << " s is outside [0, " << kMaxLatency_s << "] s");
  }
  SAIL_THROW_UNLESS(!samples.empty(), "latency histogram '" << path << "' has no samples");
  return samples;
}

LatencySpec ParseLatencySpec(const std::string& text, const std::string& stream,
                             const std::string& base_dir) {
  LatencySpec s;
  for (const std::string& item : SplitList(text)) {
    const auto eq = item.find('=');
    SAIL_THROW_UNLESS(eq != std::string::npos,
                      "latency of stream '" << stream << "': '" << item << "' is not key=value");
    const std::string key = item.substr(0, eq), value = item.substr(eq + 1);
    auto number = [&](const std::string& v) {
      try {
        size_t used = 0;
        const double d = std::stod(v, &used);
        SAIL_THROW_UNLESS(used == v.size(), "");
        return d;
      } catch (const std::exception&) {
        SAIL_THROW("latency of stream '" << stream << "': " << key << " = '" << v
                                         << "' is not a number");
      }
    };
    if (key == "fixed_s") {
      s.fixed_s = number(value);
    } else if (key == "uniform_s") {
      s.jitter = LatencySpec::Jitter::kUniform;
      s.jitter_s = number(value);
    } else if (key == "normal_s") {
      s.jitter = LatencySpec::Jitter::kNormal;
      s.jitter_s = number(value);
    } else if (key == "histogram") {
      s.jitter = LatencySpec::Jitter::kHistogram;
      const std::filesystem::path file(value);
      s.histogram_s = LoadLatencyHistogram(
          base_dir.empty() || file.is_absolute() ? value : (base_dir / file).string());
    } else if (key == "drop") {
      s.drop_probability = number(value);
    } else if (key == "burst") {
      const auto colon = value.find(':');
      SAIL_THROW_UNLESS(colon != std::string::npos,
                        "latency of stream '" << stream << "': burst needs <probability>:<length>");
      s.burst_probability = number(value.substr(0, colon));
      // A whole number of samples, checked before the conversion (a double
      // beyond int's range has no int value).
      const double length = number(value.substr(colon + 1));
      SAIL_THROW_UNLESS(length >= 0 && length <= 1000000 && length == std::floor(length),
                        "latency of stream '" << stream << "': burst length must be a whole "
                                              << "number of samples in [0, 1000000], got "
                                              << value.substr(colon + 1));
      s.burst_length = static_cast<int>(length);
    } else {
      SAIL_THROW("latency of stream '"
                 << stream << "': unknown key '" << key
                 << "' (known: fixed_s, uniform_s, normal_s, histogram, drop, burst)");
    }
  }
  ValidateLatencySpec(s, stream);
  return s;
}

LatencySampler::LatencySampler(LatencySpec spec, uint64_t seed)
    : spec_(std::move(spec)), engine_(seed) {
  ValidateLatencySpec(spec_, "sampler");
}

double LatencySampler::Uniform01() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }

LatencySampler::Draw LatencySampler::Next() {
  // Every draw consumes the same random numbers whatever happens, so one
  // stream's drops never shift another's delays.
  const double u_drop = Uniform01(), u_burst = Uniform01(), u1 = Uniform01(), u2 = Uniform01();
  Draw d;
  if (burst_left_ > 0) {
    --burst_left_;
    d.dropped = true;
  } else if (spec_.burst_probability > 0 && u_burst < spec_.burst_probability) {
    burst_left_ = spec_.burst_length - 1;
    d.dropped = true;
  } else {
    d.dropped = u_drop < spec_.drop_probability;
  }
  double jitter = 0.0;
  switch (spec_.jitter) {
    case LatencySpec::Jitter::kNone:
      break;
    case LatencySpec::Jitter::kUniform:
      jitter = spec_.jitter_s * u1;
      break;
    case LatencySpec::Jitter::kNormal: {
      // Box-Muller, truncated at zero (a delay is never negative).
      const double z = std::sqrt(-2.0 * std::log(std::max(u1, 1e-300))) * std::cos(2 * M_PI * u2);
      jitter = std::max(0.0, spec_.jitter_s * z);
      break;
    }
    case LatencySpec::Jitter::kHistogram:
      jitter = spec_.histogram_s[std::min(
          spec_.histogram_s.size() - 1,
          static_cast<size_t>(u1 * static_cast<double>(spec_.histogram_s.size())))];
      break;
  }
  d.delay_s = std::min(spec_.fixed_s + jitter, kMaxLatency_s);
  return d;
}

LatencyConfig LoadLatencyConfig(const std::string& path) {
  const YAML::Node root = yaml::LoadFile(path, "latency config");
  SAIL_THROW_UNLESS(root.IsMap(), path << ": a latency config is a map of stream: SPEC");
  yaml::CheckKeys(root, {"state", "command", "gripper", "inference", "cameras"}, path,
                  "latency config (streams)");
  const std::string dir = std::filesystem::path(path).parent_path().string();
  // A SPEC, with a relative histogram file taken from the config's folder.
  auto spec = [&](const YAML::Node& node, const std::string& stream) {
    std::string text;
    try {
      text = node.as<std::string>();
    } catch (const YAML::Exception&) {
      SAIL_THROW(yaml::Where(path, node)
                 << ": stream '" << stream << "' needs a SPEC string like \"fixed_s=0.03\"");
    }
    try {
      return ParseLatencySpec(text, stream, dir);
    } catch (const Error& e) {
      SAIL_THROW(yaml::Where(path, node) << ": " << e.what());
    }
  };
  LatencyConfig c;
  if (root["state"]) c.state = spec(root["state"], "state");
  if (root["command"]) c.command = spec(root["command"], "command");
  if (root["gripper"]) c.gripper = spec(root["gripper"], "gripper");
  if (root["inference"]) c.inference = spec(root["inference"], "inference");
  if (const YAML::Node cams = root["cameras"]) {
    SAIL_THROW_UNLESS(cams.IsMap(), yaml::Where(path, cams)
                                        << ": cameras is a map of camera: SPEC");
    for (const auto& kv : cams) {
      const std::string name = yaml::KeyName(kv.first, path, "cameras");
      const std::string camera = name == "all" ? "" : name;
      // yaml-cpp keeps both entries of a repeated key; the later would win here.
      SAIL_THROW_UNLESS(!c.cameras.count(camera), yaml::Where(path, kv.first)
                                                      << ": camera '" << name
                                                      << "' is given twice in cameras");
      c.cameras[camera] = spec(kv.second, "camera " + name);
    }
  }
  return c;
}

double LatencyPlanningBound(const LatencySpec& spec) {
  switch (spec.jitter) {
    case LatencySpec::Jitter::kUniform:
      return spec.fixed_s + spec.jitter_s;
    case LatencySpec::Jitter::kNormal:
      return spec.fixed_s + 3.0 * spec.jitter_s;
    case LatencySpec::Jitter::kHistogram:
      return spec.fixed_s + (spec.histogram_s.empty() ? 0.0
                                                      : *std::max_element(spec.histogram_s.begin(),
                                                                          spec.histogram_s.end()));
    case LatencySpec::Jitter::kNone:
      break;
  }
  return spec.fixed_s;
}

long long DelayTicks(double delay_s, double dt_s) {
  SAIL_THROW_UNLESS(dt_s > 0 && delay_s >= 0, "DelayTicks: need delay >= 0 and dt > 0");
  return std::llround(delay_s / dt_s);
}

uint64_t LatencyStreamSeed(uint64_t episode_seed, LatencyStream stream, int index) {
  const bool robot_stream = stream != LatencyStream::kCamera;
  SAIL_THROW_UNLESS(index >= 0 && index < (robot_stream ? 256 : 1000),
                    "LatencyStreamSeed: " << (robot_stream ? "robot" : "camera") << " index "
                                          << index << " is outside [0, "
                                          << (robot_stream ? 256 : 1000)
                                          << "), where stream seeds would collide");
  const auto i = static_cast<uint64_t>(index);
  uint64_t slot = 0;
  switch (stream) {
    case LatencyStream::kRobotState:
      slot = 2 * i + 1;
      break;
    case LatencyStream::kRobotCommand:
      slot = 2 * i + 2;
      break;
    case LatencyStream::kGripper:
      slot = 1000 + i;
      break;
    case LatencyStream::kCamera:
      slot = 2000 + i;
      break;
  }
  return episode_seed * 1000003ull + slot;
}

}  // namespace sail
