#include "sail/robots/robot_description.h"

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "sail/common/check.h"
#include "sail/common/data_paths.h"
#include "sail/common/yaml.h"

namespace sail::robots {

// A gripper's max_speed_m_s when its robot.yaml gives none.
constexpr double kDefaultGripperMaxSpeed_m_s = 0.2;

namespace fs = std::filesystem;

std::vector<std::string> BuiltinRobots() {
  std::vector<std::string> names;
  const fs::path root = DataPath("robots");
  if (!fs::is_directory(root)) return names;
  for (const auto& entry : fs::directory_iterator(root)) {
    if (fs::exists(entry.path() / "robot.yaml")) names.push_back(entry.path().filename().string());
  }
  std::sort(names.begin(), names.end());
  return names;
}

RobotDescription LoadRobotDescription(const std::string& name_or_path) {
  std::string file = name_or_path;
  const fs::path builtin = fs::path(DataPath("robots")) / name_or_path / "robot.yaml";
  if (name_or_path.find('/') == std::string::npos && fs::exists(builtin)) file = builtin.string();
  SAIL_THROW_UNLESS(fs::exists(file), "unknown robot '" << name_or_path
                                                        << "': not a built-in robot (see 'sail "
                                                           "model --list') and no such file");
  const YAML::Node root = yaml::LoadFile(file, "robot description");
  RobotDescription d;
  d.name = yaml::Get<std::string>(root, "name", file);
  const fs::path urdf = yaml::Get<std::string>(root, "urdf", file);
  d.urdf_path = (urdf.is_relative() ? fs::path(file).parent_path() / urdf : urdf).string();
  d.base_link = yaml::Get<std::string>(root, "base_link", file);
  d.ee_link = yaml::Get<std::string>(root, "ee_link", file);
  if (root["gripper"]) {
    const YAML::Node g = root["gripper"];
    d.gripper.joints = yaml::Get<std::vector<std::string>>(g, "joints", file);
    d.gripper.max_width_m = yaml::Get<double>(g, "max_width_m", file);
    d.gripper.max_force_n = yaml::Get<double>(g, "max_force_n", file);
    d.gripper.max_speed_m_s =
        yaml::GetOr<double>(g, "max_speed_m_s", file, kDefaultGripperMaxSpeed_m_s);
    for (const auto& [key, v] :
         {std::pair<const char*, double>{"max_width_m", d.gripper.max_width_m},
          {"max_force_n", d.gripper.max_force_n},
          {"max_speed_m_s", d.gripper.max_speed_m_s}})
      SAIL_THROW_UNLESS(std::isfinite(v) && v > 0, "'" << file << "': gripper " << key
                                                       << " must be positive and finite, got "
                                                       << v);
  }
  const auto home = yaml::Get<std::vector<double>>(root, "home_q_rad", file);
  d.home_q_rad =
      Eigen::Map<const Eigen::VectorXd>(home.data(), static_cast<Eigen::Index>(home.size()));
  return d;
}

}  // namespace sail::robots
