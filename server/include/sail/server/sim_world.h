// A simulated scene built from a WorldSpec: physics, scenery, objects,
// robots and the task's success predicate, reset to seeded randomised
// initial states and stepped one fixed tick at a time. Lockstep-safe: the
// state after k ticks is a pure function of (world, seed, commands).
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "sail/robots/urdf.h"
#include "sail/server/sim_robot.h"
#include "sail/server/task.h"
#include "sail/worlds/world_spec.h"

namespace sail::server {

struct ObjectState {
  std::string name;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();  // object frame in the world
  Eigen::Matrix<double, 6, 1> twist = Eigen::Matrix<double, 6, 1>::Zero();  // [v of CoM; w], world
  Eigen::Vector4d color_rgba = Eigen::Vector4d::Ones();                     // this episode's colour
};

// An articulated fixture's passive joints (worlds::ArticulationSpec), in
// the URDF's depth-first order.
struct ArticulationState {
  std::string name;
  std::vector<std::string> joint_names;
  Eigen::VectorXd q, qd;  // m or rad; m/s or rad/s
};

// A cloth's nodes (worlds::ClothSpec), in Bullet's patch order: node
// i + nodes_x * j is i along the cloth's x and j along its y.
struct ClothState {
  std::string name;
  int nodes_x = 0, nodes_y = 0;
  Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor> positions_m;     // world
  Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor> velocities_m_s;  // world
};

// A strip of marks (worlds::MarkSpec) as laid this episode: cell (i, j) is
// the i-th along the strip from its start and the j-th across it (from the
// right of start -> end, seen from above), each cell_along_m x
// cell_across_m.
struct MarkState {
  std::string name;
  Eigen::Vector3d start_m = Eigen::Vector3d::Zero(), end_m = Eigen::Vector3d::Zero();  // world
  double width_m = 0.0;
  int cells_along = 0, cells_across = 0;
  double cell_along_m = 0.0, cell_across_m = 0.0;
  std::vector<uint8_t> marked;  // 1: still marked; index Cell(i, j)
  int remaining = 0;            // cells still marked
  Eigen::Vector4d color_rgba = Eigen::Vector4d::Ones();

  size_t Cell(int i, int j) const {
    return static_cast<size_t>(i) * static_cast<size_t>(cells_across) + static_cast<size_t>(j);
  }
  // Unit vectors along the strip and across it (z x along), world.
  Eigen::Vector3d along() const { return (end_m - start_m).normalized(); }
  Eigen::Vector3d across() const { return Eigen::Vector3d::UnitZ().cross(along()); }
  Eigen::Vector3d CellCentre(int i, int j) const {
    return start_m + (i + 0.5) * cell_along_m * along() +
           (-width_m / 2 + (j + 0.5) * cell_across_m) * across();
  }
  double remaining_fraction() const {
    return marked.empty() ? 0.0
                          : static_cast<double>(remaining) / static_cast<double>(marked.size());
  }
};

// A strip of marks as clients observe it (its name, ends, width and the
// fraction still marked).
struct MarkReading {
  std::string name;
  Eigen::Vector3d start_m = Eigen::Vector3d::Zero(), end_m = Eigen::Vector3d::Zero();  // world
  double width_m = 0.0;
  double remaining = 0.0;  // in [0, 1]
};

// An articulated joint as clients observe it ("<articulation>/<joint>").
struct ArticulatedJoint {
  std::string name;
  double position = 0.0;  // m or rad
  double velocity = 0.0;  // m/s or rad/s
};

// A cloth corner as clients observe it ("<cloth>/<corner>").
struct ClothCorner {
  std::string name;
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();    // world
  Eigen::Vector3d velocity_m_s = Eigen::Vector3d::Zero();  // world
};

struct EpisodeStatus {
  uint64_t seed = 0;
  long long tick = 0;
  double time_s = 0.0;
  double t_max_s = 0.0;
  bool success = false;
  bool timed_out = false;
  bool done() const { return success || timed_out; }
};

class SimWorld {
 public:
  // Builds the scene and resets it with seed 0. Throws sail::Error for specs
  // that cannot be built (unknown robot, bad initial configuration, ...).
  explicit SimWorld(worlds::WorldSpec spec);
  ~SimWorld();

  // Rebuilds the whole physics scene (no solver caches carry over) with the
  // objects randomised from `seed`, robots at their initial configuration,
  // time 0, status cleared.
  void Reset(uint64_t seed);

  // One physics tick: robots apply their commands (or safe stop), physics
  // steps dt_s, the task predicate updates.
  void Step();

  const worlds::WorldSpec& spec() const { return spec_; }
  const std::string& name() const { return spec_.name; }
  double dt_s() const { return spec_.physics.dt_s; }
  long long tick() const;
  double time_s() const;

  int num_robots() const;
  SimRobot& robot(int i);
  const SimRobot& robot(int i) const;
  // Throws sail::Error naming the world's robots when `name` is unknown.
  int RobotIndex(const std::string& name) const;

  int num_objects() const;
  ObjectState object_state(int i) const;
  int ObjectIndex(const std::string& name) const;

  int num_articulations() const;
  ArticulationState articulation_state(int i) const;
  // World pose of a link of articulation i; throws sail::Error naming the
  // articulation's links when it has no `link`.
  Eigen::Isometry3d ArticulationLinkPose(int i, const std::string& link) const;
  const robots::Urdf& articulation_urdf(int i) const;
  // Every articulation's joints, articulation by articulation.
  std::vector<ArticulatedJoint> ArticulatedJoints() const;

  int num_cloths() const;
  ClothState cloth_state(int i) const;
  // Every cloth's corners, cloth by cloth, each c00, c10, c01, c11.
  std::vector<ClothCorner> ClothCorners() const;

  // Soft objects (worlds::SoftSpec) are objects: object_state gives the
  // best rigid fit of their nodes. Their nodes and surface are here.
  bool object_is_soft(int i) const;
  // World positions of soft object i's nodes (its mesh's order); throws
  // sail::Error naming the object when it is rigid.
  Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor> soft_node_positions(int i) const;
  // Soft object i's boundary triangles (node indices, counter-clockwise
  // seen from outside), fixed for the episode.
  const std::vector<std::array<int, 3>>& soft_faces(int i) const;

  int num_marks() const;
  const MarkState& mark_state(int i) const;
  // Every strip of marks as clients observe it, in world order.
  std::vector<MarkReading> MarkReadings() const;
  // The eraser's total normal force on the board of strip i in the last
  // step, N (what wipes it when at least min_force_n).
  double mark_press_force_n(int i) const;

  EpisodeStatus status() const;
  // FNV-1a over every robot's q, qd, every object's pose and twist, every
  // articulation's q, qd, every cloth's and soft object's node position and
  // velocity and every mark cell, bit for bit: equal hashes mean identical
  // states.
  uint64_t StateHash() const;

 private:
  struct Scene;
  // Fills the joints, frames, cloth corners and marks the success predicate
  // reads.
  void FillTaskReads(TaskView* view) const;
  // A gripper closing to within a pinch of its fingers pins the cloth nodes
  // between its pads to a finger (Bullet's deformable anchors); commanded
  // open past its fingers' gap, it lets them go.
  void GraspCloths();
  // A gripper closing on a soft object, both fingers' inner faces touching
  // its nodes, pins the nodes at each face to that finger; commanded open
  // past its fingers' gap, it lets them go.
  void GraspSoftObjects();
  worlds::WorldSpec spec_;
  std::vector<robots::Urdf> articulation_urdfs_;  // parsed once, like spec_
  std::unique_ptr<Scene> scene_;
  std::unique_ptr<SuccessPredicate> success_;
  EpisodeStatus status_;
};

}  // namespace sail::server
