// A robot known to sail-sim: its URDF plus the facts a controller needs that
// URDF does not say (which link is the tool, where the gripper is, home pose).
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

namespace sail::robots {

struct GripperDescription {
  std::vector<std::string> joints;  // finger joints (prismatic), each opening half the width
  double max_width_m = 0.0;         // fully open distance between the fingers
  double max_force_n = 0.0;         // grasp force limit
  double max_speed_m_s = 0.0;       // fastest the width may change
};

struct RobotDescription {
  std::string name;
  std::string urdf_path;  // absolute
  std::string base_link;  // root of the arm chain
  std::string ee_link;    // tool centre point
  GripperDescription gripper;
  Eigen::VectorXd home_q_rad;  // one value per arm joint, base to tip
};

// Names of the robots shipped in robots/ (each a folder with robot.yaml).
std::vector<std::string> BuiltinRobots();

// Loads robots/<name>/robot.yaml when `name_or_path` is a built-in robot
// name, else reads `name_or_path` as a robot.yaml file. Throws sail::Error
// naming the file and field on a missing file or field.
RobotDescription LoadRobotDescription(const std::string& name_or_path);

}  // namespace sail::robots
