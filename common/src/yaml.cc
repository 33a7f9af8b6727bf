#include "sail/common/yaml.h"

#include <algorithm>
#include <filesystem>
#include <set>

namespace sail::yaml {

YAML::Node LoadFile(const std::string& path, const char* what) {
  SAIL_THROW_UNLESS(std::filesystem::exists(path), what << " '" << path << "' does not exist");
  SAIL_THROW_UNLESS(std::filesystem::is_regular_file(path),
                    what << " '" << path << "' is not a file (a directory?)");
  try {
    return YAML::LoadFile(path);
  } catch (const YAML::Exception& e) {
    SAIL_THROW(what << " '" << path << "' is not valid YAML: line " << e.mark.line + 1 << ": "
                    << e.msg);
  } catch (const std::exception& e) {
    SAIL_THROW(what << " '" << path << "' could not be read: " << e.what());
  }
}

std::string Where(const std::string& file, const YAML::Node& node) {
  return "'" + file + "', line " + std::to_string(node.Mark().line + 1);
}

YAML::Node Require(const YAML::Node& node, const std::string& key, const std::string& file) {
  SAIL_THROW_UNLESS(node.IsMap(), Where(file, node) << ": expected a map holding '" << key << "'");
  SAIL_THROW_UNLESS(node[key], Where(file, node) << ": missing field '" << key << "'");
  return node[key];
}

Eigen::VectorXd GetVector(const YAML::Node& node, const std::string& key, const std::string& file,
                          int n) {
  const auto values = Get<std::vector<double>>(node, key, file);
  SAIL_THROW_UNLESS(n < 0 || static_cast<int>(values.size()) == n,
                    Where(file, node[key]) << ": field '" << key << "' needs " << n
                                           << " numbers, has " << values.size());
  Eigen::VectorXd v(static_cast<Eigen::Index>(values.size()));
  for (size_t i = 0; i < values.size(); ++i) {
    SAIL_THROW_UNLESS(std::isfinite(values[i]), Where(file, node[key])
                                                    << ": field '" << key << "' is not finite");
    v[static_cast<Eigen::Index>(i)] = values[i];
  }
  return v;
}

Eigen::Isometry3d GetPose(const YAML::Node& node, const std::string& key, const std::string& file) {
  const YAML::Node p = Require(node, key, file);
  CheckKeys(p, {"xyz", "rpy"}, file, key);
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  if (p["xyz"]) pose.translation() = GetVector(p, "xyz", file, 3);
  if (p["rpy"]) {
    const Eigen::Vector3d rpy = GetVector(p, "rpy", file, 3);
    pose.linear() = (Eigen::AngleAxisd(rpy.z(), Eigen::Vector3d::UnitZ()) *
                     Eigen::AngleAxisd(rpy.y(), Eigen::Vector3d::UnitY()) *
                     Eigen::AngleAxisd(rpy.x(), Eigen::Vector3d::UnitX()))
                        .toRotationMatrix();
  }
  return pose;
}

std::string KeyName(const YAML::Node& key, const std::string& file, const std::string& what) {
  SAIL_THROW_UNLESS(key.IsScalar(), Where(file, key)
                                        << ": a name in '" << what
                                        << "' must be a plain word, not a map or list");
  return key.as<std::string>();
}

void CheckKeys(const YAML::Node& node, const std::vector<std::string>& allowed,
               const std::string& file, const std::string& what) {
  SAIL_THROW_UNLESS(node.IsMap(), Where(file, node) << ": '" << what << "' must be a map");
  std::set<std::string> seen;
  for (const auto& kv : node) {
    const std::string key = KeyName(kv.first, file, what);
    // yaml-cpp keeps both entries of a repeated key and node[key] returns the
    // first: the second, usually the intended edit, would be ignored.
    SAIL_THROW_UNLESS(seen.insert(key).second, Where(file, kv.first)
                                                   << ": field '" << key << "' appears twice in '"
                                                   << what << "'");
    if (std::find(allowed.begin(), allowed.end(), key) != allowed.end()) continue;
    std::string list;
    for (const auto& a : allowed) list += " " + a;
    SAIL_THROW(Where(file, kv.first)
               << ": unknown field '" << key << "' in '" << what << "' (known:" << list << ")");
  }
}

}  // namespace sail::yaml
