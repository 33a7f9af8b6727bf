// Reading configuration YAML into plain structs with errors that name the
// file, the field and its line.
#pragma once

#include <yaml-cpp/yaml.h>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>
#include <type_traits>
#include <vector>

#include "sail/common/check.h"
#include "sail/common/enum_names.h"

namespace sail::yaml {

// Parses `path`; throws sail::Error for a missing file or malformed YAML.
YAML::Node LoadFile(const std::string& path, const char* what);

// "file, line N" of a node, for messages.
std::string Where(const std::string& file, const YAML::Node& node);

// node[key], which must exist.
YAML::Node Require(const YAML::Node& node, const std::string& key, const std::string& file);

// node[key] as T; throws when missing or of the wrong type. An enum with
// EnumNames is read by name, and an unknown name lists the valid ones.
template <typename T>
T Get(const YAML::Node& node, const std::string& key, const std::string& file) {
  YAML::Node value = Require(node, key, file);
  if constexpr (std::is_enum_v<T>) {
    const std::string name = Get<std::string>(node, key, file);
    try {
      return ParseEnum<T>(name);
    } catch (const Error& e) {
      SAIL_THROW(Where(file, value) << ": " << e.what());
    }
  } else {
    try {
      return value.as<T>();
    } catch (const YAML::Exception& e) {
      SAIL_THROW(Where(file, value) << ": field '" << key << "' has the wrong type: " << e.msg);
    }
  }
}

// node[key] as T, or `fallback` when absent.
template <typename T>
T GetOr(const YAML::Node& node, const std::string& key, const std::string& file,
        const T& fallback) {
  if (!node[key]) return fallback;
  return Get<T>(node, key, file);
}

// A list of exactly `n` numbers.
Eigen::VectorXd GetVector(const YAML::Node& node, const std::string& key, const std::string& file,
                          int n = -1);

// A pose {xyz: [x, y, z], rpy: [roll, pitch, yaw]} (both optional, default 0).
Eigen::Isometry3d GetPose(const YAML::Node& node, const std::string& key, const std::string& file);

// The name a map entry's key gives, which must be a plain scalar: a complex
// key (`? {a: 1}: ...`) or a list as a key names nothing. `what` names the map.
std::string KeyName(const YAML::Node& key, const std::string& file, const std::string& what);

// Fails on keys not in `allowed`: a typo must not be silently ignored.
void CheckKeys(const YAML::Node& node, const std::vector<std::string>& allowed,
               const std::string& file, const std::string& what);

}  // namespace sail::yaml
