// Scripted "teleoperators": for every task, an operator that watches the
// scene (privileged object poses, like a person looking at it) and sends the
// arm a tool pose and gripper command at 20 Hz, with human-like variability:
// minimum-jerk segments, a per-demo speed, slower motion near grasps and
// placements, short pauses and small corrections. The commands drive the
// low-gain teleoperation controller; what the robot actually reached is
// recorded beside them. Pure planning: no simulator, no controller inside.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "sail/worlds/world_spec.h"

namespace sail::worlds {

// What the operator sees of one arm (world frame).
struct ArmObservation {
  Eigen::Isometry3d tcp_pose = Eigen::Isometry3d::Identity();
  double gripper_width_m = 0.0;
};

// A strip of marks on a board as it lies this episode (worlds::MarkSpec).
struct MarkObservation {
  std::string name;
  Eigen::Vector3d start_m = Eigen::Vector3d::Zero(), end_m = Eigen::Vector3d::Zero();  // world
  double width_m = 0.0;
  double remaining = 0.0;  // the fraction of its cells still marked, [0, 1]
};

struct DemoObservation {
  double t_s = 0.0;                             // since the episode started
  std::vector<ArmObservation> arms;             // in world-file order
  std::vector<std::string> object_names;        // in world-file order
  std::vector<Eigen::Isometry3d> object_poses;  // world frame
  // Articulated fixtures' joints ("<articulation>/<joint>", m or rad), in
  // world-file order; empty in a world without articulations.
  std::vector<std::string> joint_names;
  std::vector<double> joint_positions;
  // Cloths' corners ("<cloth>/<corner>", world positions), cloth by cloth.
  std::vector<std::string> cloth_point_names;
  std::vector<Eigen::Vector3d> cloth_points;
  // Strips of marks, in world-file order; empty in a world without marks.
  std::vector<MarkObservation> marks;
  // Throws sail::Error naming the objects when `name` is unknown.
  const Eigen::Isometry3d& Object(const std::string& name) const;
  // Throws sail::Error naming the joints when `name` is unknown.
  double Joint(const std::string& name) const;
  // Throws sail::Error naming the cloth points when `name` is unknown.
  const Eigen::Vector3d& ClothPoint(const std::string& name) const;
  // Throws sail::Error naming the strips of marks when `name` is unknown.
  const MarkObservation& Mark(const std::string& name) const;
};

// The operator's command to one arm.
struct ArmCommand {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();  // target tool pose, world frame
  double gripper_width_m = 0.08;
  double gripper_force_n = 40.0;
  double gripper_speed_m_s = 0.15;
};

// How one operator moves, drawn per demo from its seed.
struct OperatorStyle {
  double speed_scale = 1.0;             // multiplies every segment's speed
  double pause_probability = 0.25;      // chance of a short pause after a segment
  double correction_probability = 0.5;  // chance that a fine approach first misses a little
  double correction_m = 0.006;          // size of that miss
};

class Demonstrator {
 public:
  virtual ~Demonstrator() = default;
  // Starts a demo from the first observation; `seed` draws the style and
  // every variation, so a seed gives the same operator every time.
  virtual void Reset(uint64_t seed, const DemoObservation& first) = 0;
  // The command for each arm at obs.t_s (called at 20 Hz, times increasing).
  virtual std::vector<ArmCommand> Act(const DemoObservation& obs) = 0;
  // True once the script has run to its end (the arms rest at their last command).
  virtual bool finished() const = 0;
  virtual const OperatorStyle& style() const = 0;
};

// Task names with a demonstrator: lift, stack, can, square, stacking_cups,
// plate_fruits, bimanual_serve, mug_cleanup, baking, folding_cloth,
// wiping_board, pack_chicken.
std::vector<std::string> DemonstratorTasks();

// The demonstrator for `task` in `world` (whose objects and robots it
// checks); throws sail::Error for an unknown task or a world without the
// objects the task needs.
std::unique_ptr<Demonstrator> MakeDemonstrator(const std::string& task, const WorldSpec& world);

// Minimum-jerk profile s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5 on [0, 1], clamped.
double MinimumJerk(double tau);

// A tool pose pointing straight down (tool z along -world z) with the tool x
// axis along (cos yaw, sin yaw); the fingers close across it, along the tool
// y axis (sin yaw, -cos yaw). Both robots' grippers close along tool y.
Eigen::Isometry3d TopDownPose(const Eigen::Vector3d& position_m, double yaw_rad);

}  // namespace sail::worlds
