// World files: plain structs describing a scene (robots, scenery, objects,
// cameras, randomisation, task) and their YAML loader. Format: docs/worlds.md.
// Units: SI (m, rad, kg, s). Poses are in the world frame, z up.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "sail/common/enum_names.h"
#include "sail/common/gravity.h"

namespace sail::worlds {

// A rigid shape. Exactly one kind; dimensions in metres.
struct ShapeSpec {
  enum class Kind { kBox, kCylinder, kSphere, kCup, kMesh, kBoxes };
  Kind kind = Kind::kBox;
  Eigen::Vector3d box_size_m = Eigen::Vector3d::Zero();  // kBox: full extents
  double radius_m = 0.0;                                 // kCylinder, kSphere, kCup (outer)
  double length_m = 0.0;                                 // kCylinder (along z), kCup (height)
  double wall_m = 0.0;                                   // kCup: wall and bottom thickness
  std::string mesh_path;                                 // kMesh: absolute path
  double mesh_scale = 1.0;                               // kMesh
  // kBoxes: a rigid compound of boxes (full extents, pose in the object frame),
  // e.g. a square nut with a handle or a bin.
  struct Part {
    Eigen::Vector3d size_m = Eigen::Vector3d::Zero();
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  };
  std::vector<Part> parts;
};

struct Range {
  double min = 0.0, max = 0.0;
  bool empty() const { return min == max; }
};

// Per-episode randomisation of one object, drawn from the episode seed.
struct RandomizationSpec {
  Range x_m, y_m, z_m;         // offsets added to the nominal position
  Range yaw_rad;               // rotation added about world z
  Range mass_scale{1.0, 1.0};  // multiplies mass_kg
  double color_jitter = 0.0;   // each RGB channel +- this, clamped to [0, 1]
  std::string swap_group;      // objects sharing a group swap nominal positions at random
};

struct BodySpec {
  std::string name;
  ShapeSpec shape;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  Eigen::Vector4d color_rgba{0.7, 0.7, 0.7, 1.0};
  double friction = 0.8;
  double rolling_friction = 0.0;
  double restitution = 0.0;
  std::string texture;  // renderer hint ("wood", "checker"), may be empty
};

// A soft object (a rubber chicken breast, a sponge): its box shape at rest
// filled with a grid of nodes, each grid cell split into six tetrahedra
// whose edges are springs (Bullet's deformable mass-spring model, in the
// deformable world that cloths use). The rest shape is the box rounded to a
// lump: across its length the outline narrows to its ends as an ellipse
// would (`rounding` of the way), the top layer of nodes is narrower than
// the bottom by `rounding` / 2, and the +x end is narrower and thinner than
// the -x end by `taper`. Each episode scales the shape's length and width
// by factors drawn from length_scale and width_scale (after every other
// draw of the seed), so no two pieces are alike.
struct SoftSpec {
  std::array<int, 3> nodes{7, 4, 2};                    // along the box's x, y, z; each in [2, 12]
  double elastic_stiffness = 60.0;                      // of every spring, N/m
  double damping_stiffness = 0.05;                      // of every spring, N s/m
  double rounding = 0.5;                                // in [0, 0.5] (more can fold the end cells)
  double taper = 0.0;                                   // in [0, 0.6]
  Range length_scale{1.0, 1.0}, width_scale{1.0, 1.0};  // each within [0.5, 1.5]
};

struct ObjectSpec : BodySpec {
  double mass_kg = 0.1;
  RandomizationSpec randomize;
  // Set for a soft object, whose shape must be a box; its pose is then the
  // best rigid fit of its nodes to their rest positions (docs/worlds.md).
  std::optional<SoftSpec> soft;
};

struct RobotSpec {
  std::string name;   // namespace of its topics; unique in the world
  std::string robot;  // built-in robot name or path to a robot.yaml
  Eigen::Isometry3d base_pose = Eigen::Isometry3d::Identity();
  std::optional<Eigen::VectorXd> initial_q_rad;  // default: the robot's home pose
  double initial_gripper_width_m = -1.0;         // < 0: fully open
};

// One passive joint of an articulation: where it starts, and how far the
// episode seed may move it from there.
struct ArticulationJointSpec {
  std::string joint;     // a movable joint of the URDF
  double initial = 0.0;  // m (prismatic) or rad (revolute), within the URDF limits
  Range randomize;       // offset added to `initial`, drawn from the episode seed
};

// An articulated fixture (a cabinet with a drawer, an oven with a door): a
// URDF whose root link is fixed at base_pose and whose movable joints are
// passive, held in their <limit>s and slowed by their <dynamics> damping
// (N s/m, N m s/rad) and Coulomb friction (N, N m). Stepped in the same
// fixed-step world as everything else; its joints are published as
// "<name>/<joint>" (docs/dds.md, ObjectStates_.joints).
// Limits that keep segmentation ids of articulation links in their band
// (server/camera_image.h): 500 + 24 a + link in [501, 980].
constexpr int kMaxArticulations = 20;
constexpr int kMaxArticulationLinks = 24;
// Cloths' ids are 990 + cloth, below the robots' 1000s.
constexpr int kMaxCloths = 9;

struct ArticulationSpec {
  std::string name;       // unique among robots, objects, scenery and articulations
  std::string urdf_path;  // absolute (a relative `urdf:` resolves against the world file)
  Eigen::Isometry3d base_pose = Eigen::Isometry3d::Identity();  // root link in the world
  std::vector<ArticulationJointSpec> joints;                    // joints not listed start at 0
  double friction = 0.8;                                        // contact friction of its links
};

// A cloth: a rectangular patch of nodes joined by springs along its grid
// and its diagonals (Bullet's deformable mass-spring model), with bending
// springs across two nodes, lying flat at `pose` (the patch in the pose's
// x-y plane, centred on its origin). Its corners are named c00 (-x, -y),
// c10 (+x, -y), c01 (-x, +y) and c11 (+x, +y) in that frame; a corner is
// published and judged as "<cloth>/<corner>".
struct ClothSpec {
  std::string name;
  Eigen::Vector2d size_m{0.3, 0.3};
  std::array<int, 2> nodes{12, 12};  // along x and y, each in [2, 64]
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  double mass_kg = 0.1;              // spread over the nodes
  double elastic_stiffness = 200.0;  // of every spring, N/m
  double damping_stiffness = 0.05;   // of every spring, N s/m
  double bending_stiffness = 2.0;    // of the bending springs, N/m
  double friction = 0.8;             // with what it touches
  Eigen::Vector4d color_rgba{0.8, 0.8, 0.8, 1.0};
  Range x_m, y_m, yaw_rad;  // per-episode offsets, drawn from the seed
};

// Marks on a board (a line drawn on a whiteboard): a strip of square cells
// on the top face of a box scenery body, which an eraser (a box object)
// wipes away under its lowest face, where that face lies within felt_m of
// the board, while it presses on the board with a normal force of at least
// min_force_n (its own weight resting there is less). The strip runs from
// start_m to end_m (x-y in the world, at the board's top), width_m wide, in
// cells of cell_m; the episode seed shifts it and turns it about its middle.
// Published as "<name>" with its ends and the fraction still marked
// (docs/dds.md, ObjectStates_.marks).
constexpr int kMaxMarks = 8;           // segmentation ids 981 + mark, below the cloths'
constexpr int kMaxMarkCells = 100000;  // per strip
struct MarkSpec {
  std::string name;    // unique among every named thing of the world
  std::string board;   // a box of the scenery, its top face horizontal
  std::string eraser;  // a box object
  Eigen::Vector2d start_m = Eigen::Vector2d::Zero(), end_m = Eigen::Vector2d::Zero();
  double width_m = 0.02;
  double cell_m = 0.005;
  double min_force_n = 2.0;
  double felt_m = 0.002;
  Eigen::Vector4d color_rgba{0.1, 0.15, 0.6, 1.0};
  Range x_m, y_m, yaw_rad;  // per-episode offsets, drawn from the seed
};

// A cloth corner's node index in Bullet's patch order (x fastest); -1 for
// a name that is not c00, c10, c01 or c11.
int ClothCornerNode(const ClothSpec& cloth, const std::string& corner);

struct CameraSpec {
  std::string name;
  // Optical frame (z forward, x right, y down), in the world or in the link
  // it is attached to. Written as `pose` or as `look_at: {eye, target}`.
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  std::string attach_robot;  // empty: fixed in the world
  std::string attach_link;
  int width_px = 640, height_px = 480;
  double vertical_fov_rad = 0.8;
  double near_m = 0.02, far_m = 5.0;
  double rate_hz = 30.0;
};

// What a success condition judges (docs/worlds.md, "Success").
enum class ConditionKind {
  kLifted,
  kStacked,
  kInRegion,
  kPyramid,
  kEnteredInOrder,
  kReleased,
  kJoint,
  kFolded,
  kWiped
};

// One condition on object states, judged every tick (docs/worlds.md, "Success").
struct ConditionSpec {
  ConditionKind kind = ConditionKind::kLifted;
  std::vector<std::string> objects;
  double height_m = 0.0;      // lifted: rise; stacked: max height of top over bottom (0: any);
                              // pyramid: min rise of the top over the bases
  double max_height_m = 0.0;  // pyramid: max rise of the top over the bases (0: any), so a
                              // cup still held above them is not yet a pyramid
  double tolerance_m = 0.0;   // horizontal tolerance (stacked, pyramid)
  double spacing_m = 0.0;     // pyramid: max distance between the two bases' centres
  Eigen::Vector3d region_min_m = Eigen::Vector3d::Zero();  // in_region, entered_in_order
  Eigen::Vector3d region_max_m = Eigen::Vector3d::Zero();
  double still_m_s = 0.05;  // the objects named must move slower than this (not for lifted)
  // in_region: "<articulation>/<link>" puts the region in that link's frame
  // (inside a drawer, on an oven's rack); empty: the world frame.
  std::string frame;
  // joint: "<articulation>/<joint>" lies in [joint_min, joint_max] (m or rad).
  std::string joint;
  double joint_min = 0.0, joint_max = 0.0;
  // folded: each pair of cloth corners ("<cloth>/<corner>") within
  // max_distance_m of each other (a cloth folded in half brings two pairs
  // together).
  std::vector<std::pair<std::string, std::string>> corner_pairs;
  double max_distance_m = 0.0;
  // wiped: at most max_remaining (a fraction in [0, 1)) of mark's cells
  // still marked.
  std::string mark;
  double max_remaining = 0.0;
};

// A task's success: all conditions hold together for hold_s. No conditions:
// the task never succeeds (episodes end at t_max_s).
struct SuccessSpec {
  std::vector<ConditionSpec> all;
  double hold_s = 0.0;
  bool none() const { return all.empty(); }
};

struct PhysicsSpec {
  double dt_s = 0.001;
  int solver_iterations = 50;
  int control_period_ticks = 1;  // a command holds for this many physics ticks
  // Gravity in the world frame (`gravity_m_s2: [x, y, z]`). The physics, the
  // server's robot models and a client's gravity compensation all take it
  // from here (GravityInBase).
  Eigen::Vector3d gravity_m_s2{0.0, 0.0, -kStandardGravity_m_s2};
};

struct WorldSpec {
  std::string name;
  std::string file;  // where it was loaded from
  PhysicsSpec physics;
  double t_max_s = 30.0;
  double floor_z_m = -0.75;  // an infinite floor plane below the table
  std::vector<BodySpec> scenery;
  std::vector<RobotSpec> robots;
  std::vector<ObjectSpec> objects;
  std::vector<ArticulationSpec> articulations;
  std::vector<ClothSpec> cloths;
  std::vector<MarkSpec> marks;
  std::vector<CameraSpec> cameras;
  SuccessSpec success;
};

// The world's gravity as seen from a robot's base frame (what its model's
// gravity torques need): the world-frame vector rotated into a base posed
// at `base_pose` in the world.
Eigen::Vector3d GravityInBase(const WorldSpec& world, const RobotSpec& robot);
Eigen::Vector3d GravityInBase(const Eigen::Isometry3d& base_pose,
                              const Eigen::Vector3d& gravity_world_m_s2);

// Names of the world files shipped in worlds/ (without .yaml).
std::vector<std::string> BuiltinWorlds();

// Loads worlds/<name>.yaml for a built-in name, else the file at
// `name_or_path`. Throws sail::Error naming the file, the field and its line
// for a missing file, malformed YAML, a missing or mistyped field, a
// non-positive size or mass, duplicate names, an unknown shape, robot or
// success kind, a mesh file that does not exist, or an articulation whose
// URDF is invalid, names a joint it lacks or starts a joint outside its
// limits.
WorldSpec LoadWorldSpec(const std::string& name_or_path);

// The position of the item called `name` in `items` (robots, objects,
// articulations, cloths, cameras: anything with a `name`), or -1.
template <typename T>
int IndexOfName(const std::vector<T>& items, const std::string& name) {
  for (size_t i = 0; i < items.size(); ++i)
    if (items[i].name == name) return static_cast<int>(i);
  return -1;
}

// The camera called `name`, or nullptr when the world has none of that name.
const CameraSpec* FindCamera(const WorldSpec& spec, const std::string& name);
// The world's camera names as "a, b" ("none" without cameras), for messages.
std::string CameraNames(const WorldSpec& spec);
// The robot called `name`, or nullptr; the robots' names as "a, b".
const RobotSpec* FindRobot(const WorldSpec& spec, const std::string& name);
std::string RobotNames(const WorldSpec& spec);
// The cloth called `name`, or nullptr.
const ClothSpec* FindCloth(const WorldSpec& spec, const std::string& name);
// The marks called `name`, or nullptr.
const MarkSpec* FindMark(const WorldSpec& spec, const std::string& name);
// The articulation called `name`, or nullptr; the articulations' names.
const ArticulationSpec* FindArticulation(const WorldSpec& spec, const std::string& name);
std::string ArticulationNames(const WorldSpec& spec);
// "cabinet/drawer_slide" -> {"cabinet", "drawer_slide"}; no '/': {name, ""}.
std::pair<std::string, std::string> SplitArticulated(const std::string& qualified);

}  // namespace sail::worlds

namespace sail {
template <>
struct EnumNames<worlds::ConditionKind> {
  static constexpr const char* kWhat = "success kind";
  static constexpr std::array<std::pair<worlds::ConditionKind, const char*>, 9> kNames = {
      {{worlds::ConditionKind::kLifted, "lifted"},
       {worlds::ConditionKind::kStacked, "stacked"},
       {worlds::ConditionKind::kInRegion, "in_region"},
       {worlds::ConditionKind::kPyramid, "pyramid"},
       {worlds::ConditionKind::kEnteredInOrder, "entered_in_order"},
       {worlds::ConditionKind::kReleased, "released"},
       {worlds::ConditionKind::kJoint, "joint"},
       {worlds::ConditionKind::kFolded, "folded"},
       {worlds::ConditionKind::kWiped, "wiped"}}};
};
}  // namespace sail
