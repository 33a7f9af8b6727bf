#include "sail/worlds/world_spec.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <set>

#include "sail/common/check.h"
#include "sail/common/data_paths.h"
#include "sail/common/strings.h"
#include "sail/common/yaml.h"
#include "sail/robots/urdf.h"

namespace sail::worlds {
namespace {

namespace fs = std::filesystem;
using yaml::Get;
using yaml::GetOr;
using yaml::Where;

// Everything in a world lies within this distance of its origin: a pose at
// 1e12 m is a typo or a corrupt file, and the physics would lose every
// digit of precision there.
constexpr double kMaxWorldOffset_m = 100.0;

void CheckPlace(const Eigen::Isometry3d& pose, const std::string& where, const std::string& what) {
  SAIL_THROW_UNLESS(
      pose.translation().allFinite() && pose.translation().norm() <= kMaxWorldOffset_m,
      where << ": " << what << " is " << pose.translation().norm()
            << " m from the world origin, more than " << kMaxWorldOffset_m << " m");
}

// A finite number in [lo, hi] (yaml reads .inf and .nan as numbers).
double InRange(double value, double lo, double hi, const std::string& where,
               const std::string& what) {
  SAIL_THROW_UNLESS(
      std::isfinite(value) && value >= lo && value <= hi,
      where << ": " << what << " must be in [" << lo << ", " << hi << "], got " << value);
  return value;
}

ShapeSpec ReadShape(const YAML::Node& node, const std::string& file) {
  yaml::CheckKeys(node, {"box", "cylinder", "sphere", "cup", "mesh", "boxes"}, file, "shape");
  SAIL_THROW_UNLESS(node.size() == 1, Where(file, node)
                                          << ": a shape has exactly one of box, cylinder, "
                                             "sphere, cup, mesh, boxes");
  ShapeSpec s;
  if (node["box"]) {
    s.kind = ShapeSpec::Kind::kBox;
    s.box_size_m = yaml::GetVector(node, "box", file, 3);
    SAIL_THROW_UNLESS(s.box_size_m.minCoeff() > 0 && s.box_size_m.maxCoeff() <= 100,
                      Where(file, node["box"]) << ": box sizes must be positive and at most 100 m");
  } else if (node["boxes"]) {
    s.kind = ShapeSpec::Kind::kBoxes;
    const YAML::Node list = node["boxes"];
    SAIL_THROW_UNLESS(list.IsSequence() && list.size() > 0,
                      Where(file, list)
                          << ": 'boxes' must be a non-empty list of {size, xyz, rpy}");
    for (const auto& b : list) {
      yaml::CheckKeys(b, {"size", "xyz", "rpy"}, file, "boxes part");
      ShapeSpec::Part part;
      part.size_m = yaml::GetVector(b, "size", file, 3);
      SAIL_THROW_UNLESS(part.size_m.minCoeff() > 0, Where(file, b)
                                                        << ": box sizes must be positive");
      YAML::Node pose;
      if (b["xyz"]) pose["xyz"] = b["xyz"];
      if (b["rpy"]) pose["rpy"] = b["rpy"];
      YAML::Node holder;
      holder["pose"] = pose;
      part.pose = yaml::GetPose(holder, "pose", file);
      s.parts.push_back(part);
    }
  } else if (node["sphere"]) {
    s.kind = ShapeSpec::Kind::kSphere;
    const YAML::Node n = node["sphere"];
    yaml::CheckKeys(n, {"radius_m"}, file, "sphere");
    s.radius_m = InRange(Get<double>(n, "radius_m", file), 1e-4, 10, Where(file, n), "radius_m");
  } else if (node["cylinder"]) {
    s.kind = ShapeSpec::Kind::kCylinder;
    const YAML::Node n = node["cylinder"];
    yaml::CheckKeys(n, {"radius_m", "length_m"}, file, "cylinder");
    s.radius_m = InRange(Get<double>(n, "radius_m", file), 1e-4, 10, Where(file, n), "radius_m");
    s.length_m = InRange(Get<double>(n, "length_m", file), 1e-4, 10, Where(file, n), "length_m");
  } else if (node["cup"]) {
    s.kind = ShapeSpec::Kind::kCup;
    const YAML::Node n = node["cup"];
    yaml::CheckKeys(n, {"radius_m", "height_m", "wall_m"}, file, "cup");
    s.radius_m = InRange(Get<double>(n, "radius_m", file), 1e-4, 10, Where(file, n), "radius_m");
    s.length_m = InRange(Get<double>(n, "height_m", file), 1e-4, 10, Where(file, n), "height_m");
    s.wall_m = InRange(Get<double>(n, "wall_m", file), 1e-5, 10, Where(file, n), "wall_m");
    SAIL_THROW_UNLESS(s.wall_m > 0 && 2 * s.wall_m < s.radius_m && s.wall_m < s.length_m,
                      Where(file, n)
                          << ": cup wall_m must be positive and thinner than radius and height");
  } else {
    s.kind = ShapeSpec::Kind::kMesh;
    const YAML::Node n = node["mesh"];
    yaml::CheckKeys(n, {"file", "scale"}, file, "mesh");
    const fs::path p = Get<std::string>(n, "file", file);
    s.mesh_path =
        (p.is_relative() ? fs::path(file).parent_path() / p : p).lexically_normal().string();
    s.mesh_scale =
        InRange(GetOr<double>(n, "scale", file, 1.0), 1e-4, 1e4, Where(file, n), "scale");
    SAIL_THROW_UNLESS(fs::exists(s.mesh_path),
                      Where(file, n) << ": mesh file '" << s.mesh_path << "' does not exist");
  }
  if (s.kind != ShapeSpec::Kind::kBox && s.kind != ShapeSpec::Kind::kMesh &&
      s.kind != ShapeSpec::Kind::kBoxes) {
    SAIL_THROW_UNLESS(s.radius_m > 0, Where(file, node) << ": radius_m must be positive");
    SAIL_THROW_UNLESS(s.kind == ShapeSpec::Kind::kSphere || s.length_m > 0,
                      Where(file, node) << ": length/height must be positive");
  }
  return s;
}

Range ReadRange(const YAML::Node& node, const std::string& key, const std::string& file,
                Range fallback) {
  if (!node[key]) return fallback;
  const Eigen::VectorXd v = yaml::GetVector(node, key, file, 2);
  SAIL_THROW_UNLESS(v[0] <= v[1], Where(file, node[key])
                                      << ": range '" << key << "' has min > max");
  return {v[0], v[1]};
}

const std::vector<std::string> kTextures = {"wood", "checker"};

void ReadBody(const YAML::Node& node, const std::string& file, BodySpec* b) {
  b->name = Get<std::string>(node, "name", file);
  b->shape = ReadShape(yaml::Require(node, "shape", file), file);
  if (node["pose"]) b->pose = yaml::GetPose(node, "pose", file);
  CheckPlace(b->pose, Where(file, node), "'" + b->name + "' pose");
  if (node["color"]) b->color_rgba = yaml::GetVector(node, "color", file, 4);
  SAIL_THROW_UNLESS(b->color_rgba.minCoeff() >= 0 && b->color_rgba.maxCoeff() <= 1,
                    Where(file, node["color"])
                        << ": '" << b->name << "' color components must be in [0, 1]");
  b->friction = GetOr<double>(node, "friction", file, b->friction);
  b->rolling_friction = GetOr<double>(node, "rolling_friction", file, b->rolling_friction);
  b->restitution = GetOr<double>(node, "restitution", file, b->restitution);
  b->texture = GetOr<std::string>(node, "texture", file, "");
  SAIL_THROW_UNLESS(b->texture.empty() || std::find(kTextures.begin(), kTextures.end(),
                                                    b->texture) != kTextures.end(),
                    Where(file, node["texture"]) << ": unknown texture '" << b->texture
                                                 << "' (known: " << Join(kTextures) << ")");
  InRange(b->friction, 0, 100, Where(file, node), "friction");
  InRange(b->rolling_friction, 0, 100, Where(file, node), "rolling_friction");
  InRange(b->restitution, 0, 1, Where(file, node), "restitution");
}

const std::vector<std::string> kBodyKeys = {
    "name", "shape", "pose", "color", "friction", "rolling_friction", "restitution", "texture"};

std::vector<std::string> With(std::vector<std::string> keys,
                              std::initializer_list<std::string> more) {
  keys.insert(keys.end(), more);
  return keys;
}

// `nodes:` of a cloth (N = 2) or a soft object (N = 3): N whole numbers,
// each in [2, max].
template <size_t N>
std::array<int, N> ReadNodeCounts(const YAML::Node& node, const std::string& file, int max,
                                  const std::string& where) {
  const Eigen::VectorXd n = yaml::GetVector(node, "nodes", file, static_cast<int>(N));
  std::array<int, N> counts{};
  for (size_t k = 0; k < N; ++k) {
    const double v = n[static_cast<Eigen::Index>(k)];
    SAIL_THROW_UNLESS(v == std::round(v) && v >= 2 && v <= max,
                      where << " nodes must be " << (N == 2 ? "two" : "three")
                            << " whole numbers in [2, " << max << "], got [" << n.transpose()
                            << "]");
    counts[k] = static_cast<int>(v);
  }
  return counts;
}

// A soft object's grid, springs, rest shape and per-episode scales; every
// value in a range a table-top soft object can have.
SoftSpec ReadSoft(const YAML::Node& node, const ObjectSpec& o, const std::string& file) {
  yaml::CheckKeys(node,
                  {"nodes", "elastic_stiffness", "damping_stiffness", "rounding", "taper",
                   "length_scale", "width_scale"},
                  file, "soft");
  const std::string where = Where(file, node) + ": soft object '" + o.name + "'";
  SAIL_THROW_UNLESS(o.shape.kind == ShapeSpec::Kind::kBox,
                    where << " needs a box shape (its rest shape before rounding)");
  SAIL_THROW_UNLESS(o.shape.box_size_m.minCoeff() >= 0.005 && o.shape.box_size_m.maxCoeff() <= 1,
                    where << " box must be 5 mm to 1 m along each axis, got ["
                          << o.shape.box_size_m.transpose() << "]");
  SoftSpec s;
  if (node["nodes"]) s.nodes = ReadNodeCounts<3>(node, file, 12, where);
  s.elastic_stiffness = InRange(GetOr<double>(node, "elastic_stiffness", file, s.elastic_stiffness),
                                1e-2, 1e5, where, "elastic_stiffness");
  s.damping_stiffness = InRange(GetOr<double>(node, "damping_stiffness", file, s.damping_stiffness),
                                0, 1e3, where, "damping_stiffness");
  s.rounding =
      InRange(GetOr<double>(node, "rounding", file, s.rounding), 0, 0.5, where, "rounding");
  s.taper = InRange(GetOr<double>(node, "taper", file, s.taper), 0, 0.6, where, "taper");
  s.length_scale = ReadRange(node, "length_scale", file, {1.0, 1.0});
  s.width_scale = ReadRange(node, "width_scale", file, {1.0, 1.0});
  for (const Range* r : {&s.length_scale, &s.width_scale})
    SAIL_THROW_UNLESS(r->min >= 0.5 && r->max <= 1.5,
                      where << " length_scale and width_scale must lie within [0.5, 1.5], got ["
                            << r->min << ", " << r->max << "]");
  return s;
}

ObjectSpec ReadObject(const YAML::Node& node, const std::string& file) {
  yaml::CheckKeys(node, With(kBodyKeys, {"mass_kg", "randomize", "soft"}), file, "object");
  ObjectSpec o;
  ReadBody(node, file, &o);
  o.mass_kg = Get<double>(node, "mass_kg", file);
  SAIL_THROW_UNLESS(std::isfinite(o.mass_kg) && o.mass_kg > 0 && o.mass_kg <= 1000,
                    Where(file, node)
                        << ": object '" << o.name
                        << "' mass_kg must be positive (at most 1000), got " << o.mass_kg);
  if (const YAML::Node r = node["randomize"]) {
    yaml::CheckKeys(r, {"x_m", "y_m", "z_m", "yaw_rad", "mass_scale", "color_jitter", "swap_group"},
                    file, "randomize");
    o.randomize.x_m = ReadRange(r, "x_m", file, {});
    o.randomize.y_m = ReadRange(r, "y_m", file, {});
    o.randomize.z_m = ReadRange(r, "z_m", file, {});
    o.randomize.yaw_rad = ReadRange(r, "yaw_rad", file, {});
    o.randomize.mass_scale = ReadRange(r, "mass_scale", file, {1.0, 1.0});
    o.randomize.color_jitter = GetOr<double>(r, "color_jitter", file, 0.0);
    o.randomize.swap_group = GetOr<std::string>(r, "swap_group", file, "");
    SAIL_THROW_UNLESS(o.randomize.mass_scale.min > 0, Where(file, r)
                                                          << ": mass_scale must be positive");
  }
  if (const YAML::Node n = node["soft"]) o.soft = ReadSoft(n, o, file);
  return o;
}

RobotSpec ReadRobot(const YAML::Node& node, const std::string& file) {
  yaml::CheckKeys(node, {"name", "robot", "base_pose", "initial_q_rad", "initial_gripper_width_m"},
                  file, "robot");
  RobotSpec r;
  r.name = Get<std::string>(node, "name", file);
  r.robot = Get<std::string>(node, "robot", file);
  if (node["base_pose"]) r.base_pose = yaml::GetPose(node, "base_pose", file);
  CheckPlace(r.base_pose, Where(file, node), "robot base_pose");
  if (node["initial_q_rad"]) r.initial_q_rad = yaml::GetVector(node, "initial_q_rad", file);
  r.initial_gripper_width_m = GetOr<double>(node, "initial_gripper_width_m", file, -1.0);
  return r;
}

// `urdf:` resolved against the world file; `joints:` maps joint names to
// {initial, randomize}. The URDF itself is checked in CheckArticulation.
ArticulationSpec ReadArticulation(const YAML::Node& node, const std::string& file) {
  yaml::CheckKeys(node, {"name", "urdf", "base_pose", "joints", "friction"}, file, "articulation");
  ArticulationSpec a;
  a.name = Get<std::string>(node, "name", file);
  const fs::path p = Get<std::string>(node, "urdf", file);
  a.urdf_path =
      (p.is_relative() ? fs::path(file).parent_path() / p : p).lexically_normal().string();
  SAIL_THROW_UNLESS(fs::exists(a.urdf_path), Where(file, node["urdf"])
                                                 << ": articulation '" << a.name << "' URDF '"
                                                 << a.urdf_path << "' does not exist");
  if (node["base_pose"]) a.base_pose = yaml::GetPose(node, "base_pose", file);
  CheckPlace(a.base_pose, Where(file, node), "articulation '" + a.name + "' base_pose");
  a.friction = InRange(GetOr<double>(node, "friction", file, a.friction), 0, 100, Where(file, node),
                       "friction");
  if (const YAML::Node joints = node["joints"]) {
    SAIL_THROW_UNLESS(joints.IsMap(), Where(file, joints) << ": articulation '" << a.name
                                                          << "' joints must map joint names to "
                                                             "{initial, randomize}");
    for (const auto& entry : joints) {
      ArticulationJointSpec j;
      j.joint = entry.first.as<std::string>();
      const YAML::Node v = entry.second;
      yaml::CheckKeys(v, {"initial", "randomize"}, file, "articulation joint");
      j.initial = GetOr<double>(v, "initial", file, 0.0);
      SAIL_THROW_UNLESS(std::isfinite(j.initial),
                        Where(file, v) << ": joint '" << j.joint << "' initial must be finite");
      j.randomize = ReadRange(v, "randomize", file, {});
      for (const auto& other : a.joints)
        SAIL_THROW_UNLESS(other.joint != j.joint,
                          Where(file, v) << ": joint '" << j.joint << "' is listed twice");
      a.joints.push_back(j);
    }
  }
  return a;
}

// The articulation's URDF parses, every listed joint is one of its movable
// joints, and the joint's whole randomised start lies within its limits.
// Returns the parsed URDF (the success conditions are checked against it).
robots::Urdf CheckArticulation(const ArticulationSpec& a, const std::string& file) {
  const std::string where = "world '" + file + "': articulation '" + a.name + "'";
  robots::Urdf urdf;
  try {
    urdf = robots::LoadUrdf(a.urdf_path);
  } catch (const Error& e) {
    SAIL_THROW(where << ": " << e.what());
  }
  SAIL_THROW_UNLESS(static_cast<int>(urdf.model->links_.size()) <= kMaxArticulationLinks,
                    where << ": '" << a.urdf_path << "' has " << urdf.model->links_.size()
                          << " links, more than the " << kMaxArticulationLinks
                          << " an articulation may have");
  for (const ArticulationJointSpec& j : a.joints) {
    const auto joint = urdf.model->getJoint(j.joint);
    SAIL_THROW_UNLESS(
        joint && (joint->type == urdf::Joint::PRISMATIC || joint->type == urdf::Joint::REVOLUTE ||
                  joint->type == urdf::Joint::CONTINUOUS),
        where << " lists joint '" << j.joint << "', which is not a movable joint of '"
              << a.urdf_path << "'");
    if (joint->type == urdf::Joint::CONTINUOUS || !joint->limits) continue;
    const double lo = j.initial + j.randomize.min, hi = j.initial + j.randomize.max;
    SAIL_THROW_UNLESS(lo >= joint->limits->lower && hi <= joint->limits->upper,
                      where << ": joint '" << j.joint << "' starts in [" << lo << ", " << hi
                            << "], outside its limits [" << joint->limits->lower << ", "
                            << joint->limits->upper << "]");
  }
  return urdf;
}

// A cloth's patch, stiffness and randomisation; every value in a range a
// table-top cloth can have.
ClothSpec ReadCloth(const YAML::Node& node, const std::string& file) {
  yaml::CheckKeys(node,
                  {"name", "size_m", "nodes", "pose", "mass_kg", "elastic_stiffness",
                   "damping_stiffness", "bending_stiffness", "friction", "color", "randomize"},
                  file, "cloth");
  ClothSpec c;
  c.name = Get<std::string>(node, "name", file);
  const std::string where = Where(file, node) + ": cloth '" + c.name + "'";
  if (node["size_m"]) c.size_m = yaml::GetVector(node, "size_m", file, 2);
  SAIL_THROW_UNLESS(
      c.size_m.allFinite() && c.size_m.minCoeff() >= 0.01 && c.size_m.maxCoeff() <= 5,
      where << " size_m must be in [0.01, 5] m, got [" << c.size_m.transpose() << "]");
  if (node["nodes"]) c.nodes = ReadNodeCounts<2>(node, file, 64, where);
  if (node["pose"]) c.pose = yaml::GetPose(node, "pose", file);
  CheckPlace(c.pose, Where(file, node), "cloth '" + c.name + "' pose");
  c.mass_kg = InRange(GetOr<double>(node, "mass_kg", file, c.mass_kg), 1e-4, 100, where, "mass_kg");
  c.elastic_stiffness = InRange(GetOr<double>(node, "elastic_stiffness", file, c.elastic_stiffness),
                                1e-3, 1e6, where, "elastic_stiffness");
  c.damping_stiffness = InRange(GetOr<double>(node, "damping_stiffness", file, c.damping_stiffness),
                                0, 1e4, where, "damping_stiffness");
  c.bending_stiffness = InRange(GetOr<double>(node, "bending_stiffness", file, c.bending_stiffness),
                                0, 1e6, where, "bending_stiffness");
  c.friction =
      InRange(GetOr<double>(node, "friction", file, c.friction), 0, 100, where, "friction");
  if (node["color"]) c.color_rgba = yaml::GetVector(node, "color", file, 4);
  SAIL_THROW_UNLESS(c.color_rgba.minCoeff() >= 0 && c.color_rgba.maxCoeff() <= 1,
                    where << " color components must be in [0, 1]");
  if (const YAML::Node r = node["randomize"]) {
    yaml::CheckKeys(r, {"x_m", "y_m", "yaw_rad"}, file, "cloth randomize");
    c.x_m = ReadRange(r, "x_m", file, {});
    c.y_m = ReadRange(r, "y_m", file, {});
    c.yaw_rad = ReadRange(r, "yaw_rad", file, {});
  }
  return c;
}

// Bullet's deformable world applies one mass-spring force to all its soft
// bodies (server::DeformableForces), so a world's cloths and soft objects
// share their springs' elastic and damping stiffness, and its cloths their
// bending stiffness.
void CheckDeformableStiffness(const WorldSpec& w, const std::string& file) {
  struct Springs {
    std::string what;
    double elastic, damping;
  };
  std::vector<Springs> all;
  for (const ClothSpec& c : w.cloths)
    all.push_back({"cloth '" + c.name + "'", c.elastic_stiffness, c.damping_stiffness});
  for (const ObjectSpec& o : w.objects)
    if (o.soft)
      all.push_back(
          {"soft object '" + o.name + "'", o.soft->elastic_stiffness, o.soft->damping_stiffness});
  for (const Springs& s : all)
    SAIL_THROW_UNLESS(s.elastic == all[0].elastic && s.damping == all[0].damping,
                      "world '" << file << "': " << s.what << " has elastic_stiffness " << s.elastic
                                << " and damping_stiffness " << s.damping << ", " << all[0].what
                                << " " << all[0].elastic << " and " << all[0].damping
                                << "; a world's soft bodies share one mass-spring force (Bullet's "
                                   "deformable world), so give them the same stiffness");
  for (const ClothSpec& c : w.cloths)
    SAIL_THROW_UNLESS(c.bending_stiffness == w.cloths[0].bending_stiffness,
                      "world '" << file << "': cloth '" << c.name << "' has bending_stiffness "
                                << c.bending_stiffness << ", cloth '" << w.cloths[0].name << "' "
                                << w.cloths[0].bending_stiffness
                                << "; a world's cloths share one bending stiffness");
}

// A strip of marks on a board; which board and eraser it names is checked
// against the world once everything is read (CheckMark).
MarkSpec ReadMark(const YAML::Node& node, const std::string& file) {
  yaml::CheckKeys(node,
                  {"name", "board", "eraser", "start_m", "end_m", "width_m", "cell_m",
                   "min_force_n", "felt_m", "color", "randomize"},
                  file, "marks");
  MarkSpec m;
  m.name = Get<std::string>(node, "name", file);
  const std::string where = Where(file, node) + ": marks '" + m.name + "'";
  m.board = Get<std::string>(node, "board", file);
  m.eraser = Get<std::string>(node, "eraser", file);
  m.start_m = yaml::GetVector(node, "start_m", file, 2);
  m.end_m = yaml::GetVector(node, "end_m", file, 2);
  SAIL_THROW_UNLESS(m.start_m.allFinite() && m.end_m.allFinite() &&
                        m.start_m.norm() <= kMaxWorldOffset_m &&
                        m.end_m.norm() <= kMaxWorldOffset_m,
                    where << " start_m and end_m must be finite and within " << kMaxWorldOffset_m
                          << " m of the origin");
  m.width_m = InRange(GetOr<double>(node, "width_m", file, m.width_m), 1e-3, 1, where, "width_m");
  m.cell_m = InRange(GetOr<double>(node, "cell_m", file, m.cell_m), 5e-4, 0.1, where, "cell_m");
  const double length_m = (m.end_m - m.start_m).norm();
  SAIL_THROW_UNLESS(length_m >= m.cell_m, where << " runs " << length_m
                                                << " m from start_m to end_m, less than one "
                                                << m.cell_m << " m cell");
  const double cells = std::ceil(length_m / m.cell_m) * std::ceil(m.width_m / m.cell_m);
  SAIL_THROW_UNLESS(cells <= kMaxMarkCells, where << " has " << cells << " cells of " << m.cell_m
                                                  << " m, more than " << kMaxMarkCells
                                                  << "; use a larger cell_m");
  m.min_force_n = InRange(GetOr<double>(node, "min_force_n", file, m.min_force_n), 0, 1e4, where,
                          "min_force_n");
  m.felt_m = InRange(GetOr<double>(node, "felt_m", file, m.felt_m), 0, 0.05, where, "felt_m");
  if (node["color"]) m.color_rgba = yaml::GetVector(node, "color", file, 4);
  SAIL_THROW_UNLESS(m.color_rgba.minCoeff() >= 0 && m.color_rgba.maxCoeff() <= 1,
                    where << " color components must be in [0, 1]");
  if (const YAML::Node r = node["randomize"]) {
    yaml::CheckKeys(r, {"x_m", "y_m", "yaw_rad"}, file, "marks randomize");
    m.x_m = ReadRange(r, "x_m", file, {});
    m.y_m = ReadRange(r, "y_m", file, {});
    m.yaw_rad = ReadRange(r, "yaw_rad", file, {});
  }
  return m;
}

// Optical frame (z forward, x right, y down) at `eye` looking at `target`,
// with world z up.
Eigen::Isometry3d LookAt(const Eigen::Vector3d& eye, const Eigen::Vector3d& target) {
  const Eigen::Vector3d forward = (target - eye).normalized();
  Eigen::Vector3d right = forward.cross(Eigen::Vector3d::UnitZ());
  if (right.norm() < 1e-6) right = Eigen::Vector3d::UnitY() * -1.0;  // looking straight down or up
  right.normalize();
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear().col(0) = right;
  pose.linear().col(1) = forward.cross(right);
  pose.linear().col(2) = forward;
  pose.translation() = eye;
  return pose;
}

CameraSpec ReadCamera(const YAML::Node& node, const std::string& file) {
  yaml::CheckKeys(node,
                  {"name", "pose", "look_at", "attach_to", "width_px", "height_px",
                   "vertical_fov_rad", "near_m", "far_m", "rate_hz"},
                  file, "camera");
  CameraSpec c;
  c.name = Get<std::string>(node, "name", file);
  SAIL_THROW_UNLESS(!(node["pose"] && node["look_at"]),
                    Where(file, node) << ": camera '" << c.name << "' has both pose and look_at");
  if (node["pose"]) c.pose = yaml::GetPose(node, "pose", file);
  if (const YAML::Node l = node["look_at"]) {
    yaml::CheckKeys(l, {"eye", "target"}, file, "look_at");
    const Eigen::Vector3d eye = yaml::GetVector(l, "eye", file, 3);
    const Eigen::Vector3d target = yaml::GetVector(l, "target", file, 3);
    SAIL_THROW_UNLESS((target - eye).norm() > 1e-3,
                      Where(file, l) << ": camera '" << c.name
                                     << "' looks at its own eye (eye and target closer than 1 mm)");
    c.pose = LookAt(eye, target);
  }
  if (const YAML::Node a = node["attach_to"]) {
    yaml::CheckKeys(a, {"robot", "link"}, file, "attach_to");
    c.attach_robot = Get<std::string>(a, "robot", file);
    c.attach_link = Get<std::string>(a, "link", file);
  }
  CheckPlace(c.pose, Where(file, node), "camera '" + c.name + "'");
  c.width_px = GetOr<int>(node, "width_px", file, c.width_px);
  c.height_px = GetOr<int>(node, "height_px", file, c.height_px);
  c.vertical_fov_rad = GetOr<double>(node, "vertical_fov_rad", file, c.vertical_fov_rad);
  c.near_m = GetOr<double>(node, "near_m", file, c.near_m);
  c.far_m = GetOr<double>(node, "far_m", file, c.far_m);
  c.rate_hz = GetOr<double>(node, "rate_hz", file, c.rate_hz);
  SAIL_THROW_UNLESS(c.width_px > 0 && c.height_px > 0 && c.width_px <= 4096 && c.height_px <= 4096,
                    Where(file, node) << ": camera size must be in 1..4096 px");
  SAIL_THROW_UNLESS(c.vertical_fov_rad > 0 && c.vertical_fov_rad < 3.1,
                    Where(file, node) << ": vertical_fov_rad out of range");
  SAIL_THROW_UNLESS(c.near_m > 0 && c.far_m > c.near_m, Where(file, node)
                                                            << ": need 0 < near_m < far_m");
  SAIL_THROW_UNLESS(c.rate_hz > 0 && c.rate_hz <= 1000, Where(file, node)
                                                            << ": rate_hz must be in (0, 1000]");
  return c;
}

// How many objects each condition kind names (0: one or more).
constexpr size_t kNoObjects = static_cast<size_t>(-1);
size_t ObjectsNeeded(ConditionKind kind) {
  switch (kind) {
    case ConditionKind::kLifted:
      return 1;
    case ConditionKind::kStacked:
    case ConditionKind::kEnteredInOrder:
      return 2;
    case ConditionKind::kPyramid:
      return 3;
    case ConditionKind::kInRegion:
    case ConditionKind::kReleased:
      return 0;
    case ConditionKind::kJoint:
    case ConditionKind::kFolded:
    case ConditionKind::kWiped:
      return kNoObjects;
  }
  return 0;
}

ConditionSpec ReadCondition(const YAML::Node& node, const std::string& file) {
  yaml::CheckKeys(node,
                  {"kind", "objects", "height_m", "max_height_m", "tolerance_m", "spacing_m",
                   "region", "frame", "still_m_s", "hold_s", "joint", "min", "max", "pairs",
                   "max_distance_m", "mark", "max_remaining"},
                  file, "success condition");
  ConditionSpec c;
  try {
    c.kind = Get<ConditionKind>(node, "kind", file);
  } catch (const Error& e) {
    SAIL_THROW(e.what() << " (or 'none' alone, or 'all: [conditions]')");
  }
  const char* kind = EnumName(c.kind);
  const size_t need = ObjectsNeeded(c.kind);
  if (c.kind == ConditionKind::kFolded) {
    // folded: pairs of cloth corners brought together.
    yaml::CheckKeys(node, {"kind", "pairs", "max_distance_m", "hold_s"}, file, "folded condition");
    const auto pairs = Get<std::vector<std::vector<std::string>>>(node, "pairs", file);
    SAIL_THROW_UNLESS(!pairs.empty(), Where(file, node) << ": folded needs at least one pair");
    for (const auto& p : pairs) {
      SAIL_THROW_UNLESS(p.size() == 2, Where(file, node) << ": folded pairs are [<cloth>/<corner>, "
                                                            "<cloth>/<corner>], got "
                                                         << p.size() << " names");
      c.corner_pairs.emplace_back(p[0], p[1]);
    }
    c.max_distance_m = Get<double>(node, "max_distance_m", file);
    SAIL_THROW_UNLESS(std::isfinite(c.max_distance_m) && c.max_distance_m > 0,
                      Where(file, node) << ": folded needs max_distance_m > 0");
    return c;
  }
  if (c.kind == ConditionKind::kWiped) {
    // wiped: a strip of marks with at most max_remaining of it left.
    yaml::CheckKeys(node, {"kind", "mark", "max_remaining", "hold_s"}, file, "wiped condition");
    c.mark = Get<std::string>(node, "mark", file);
    c.max_remaining = Get<double>(node, "max_remaining", file);
    SAIL_THROW_UNLESS(std::isfinite(c.max_remaining) && c.max_remaining >= 0 && c.max_remaining < 1,
                      Where(file, node)
                          << ": wiped needs max_remaining in [0, 1), got " << c.max_remaining);
    return c;
  }
  SAIL_THROW_UNLESS(!node["mark"] && !node["max_remaining"],
                    Where(file, node) << ": mark and max_remaining are for success kind 'wiped'");
  if (need == kNoObjects) {
    // joint: one articulated joint within [min, max].
    yaml::CheckKeys(node, {"kind", "joint", "min", "max", "hold_s"}, file, "joint condition");
    c.joint = Get<std::string>(node, "joint", file);
    c.joint_min = Get<double>(node, "min", file);
    c.joint_max = Get<double>(node, "max", file);
    SAIL_THROW_UNLESS(
        std::isfinite(c.joint_min) && std::isfinite(c.joint_max) && c.joint_min <= c.joint_max,
        Where(file, node) << ": joint condition needs finite min <= max, got [" << c.joint_min
                          << ", " << c.joint_max << "]");
    return c;
  }
  SAIL_THROW_UNLESS(!node["joint"] && !node["min"] && !node["max"],
                    Where(file, node) << ": joint, min and max are for success kind 'joint'");
  SAIL_THROW_UNLESS(!node["pairs"] && !node["max_distance_m"],
                    Where(file, node)
                        << ": pairs and max_distance_m are for success kind 'folded'");
  c.objects = Get<std::vector<std::string>>(node, "objects", file);
  SAIL_THROW_UNLESS(need == 0 ? !c.objects.empty() : c.objects.size() == need,
                    Where(file, node) << ": success kind '" << kind << "' needs "
                                      << (need == 0 ? "one or more" : std::to_string(need))
                                      << " object(s), got " << c.objects.size());
  c.height_m = GetOr<double>(node, "height_m", file, 0.0);
  c.tolerance_m = GetOr<double>(node, "tolerance_m", file, 0.0);
  c.spacing_m = GetOr<double>(node, "spacing_m", file, 0.0);
  c.max_height_m = GetOr<double>(node, "max_height_m", file, 0.0);
  c.still_m_s = GetOr<double>(node, "still_m_s", file, c.still_m_s);
  SAIL_THROW_UNLESS(c.height_m >= 0 && c.tolerance_m >= 0 && c.spacing_m >= 0 && c.still_m_s > 0,
                    Where(file, node) << ": success distances must be >= 0 and still_m_s > 0");
  if (c.kind == ConditionKind::kInRegion || c.kind == ConditionKind::kEnteredInOrder) {
    const YAML::Node r = yaml::Require(node, "region", file);
    yaml::CheckKeys(r, {"min", "max"}, file, "region");
    c.region_min_m = yaml::GetVector(r, "min", file, 3);
    c.region_max_m = yaml::GetVector(r, "max", file, 3);
    SAIL_THROW_UNLESS((c.region_max_m - c.region_min_m).minCoeff() > 0,
                      Where(file, r) << ": region needs min < max on every axis");
  }
  c.frame = GetOr<std::string>(node, "frame", file, "");
  SAIL_THROW_UNLESS(c.frame.empty() || c.kind == ConditionKind::kInRegion,
                    Where(file, node) << ": frame is for in_region only");
  if (c.kind == ConditionKind::kStacked || c.kind == ConditionKind::kPyramid)
    SAIL_THROW_UNLESS(c.tolerance_m > 0,
                      Where(file, node) << ": success kind '" << kind << "' needs tolerance_m > 0");
  SAIL_THROW_UNLESS(c.max_height_m == 0 || c.kind == ConditionKind::kPyramid,
                    Where(file, node) << ": max_height_m is for pyramid only (stacked caps the "
                                         "rise with height_m)");
  if (c.kind == ConditionKind::kPyramid)
    SAIL_THROW_UNLESS(
        c.spacing_m > 0 && c.height_m > 0 && (c.max_height_m == 0 || c.max_height_m > c.height_m),
        Where(file, node) << ": pyramid needs spacing_m > 0, height_m > 0 and "
                             "max_height_m 0 (any) or > height_m");
  return c;
}

// `success:` is `kind: none`, one condition with its hold_s, or
// `{all: [conditions], hold_s}`.
SuccessSpec ReadSuccess(const YAML::Node& node, const std::string& file) {
  SuccessSpec s;
  s.hold_s = GetOr<double>(node, "hold_s", file, 0.0);
  SAIL_THROW_UNLESS(s.hold_s >= 0, Where(file, node) << ": hold_s must be >= 0");
  if (node["all"]) {
    yaml::CheckKeys(node, {"all", "hold_s"}, file, "success");
    const YAML::Node list = node["all"];
    SAIL_THROW_UNLESS(list.IsSequence() && list.size() > 0,
                      Where(file, list) << ": 'all' must be a non-empty list of conditions");
    for (const auto& c : list) s.all.push_back(ReadCondition(c, file));
    return s;
  }
  if (Get<std::string>(node, "kind", file) == "none") {
    yaml::CheckKeys(node, {"kind"}, file, "success");
    return s;
  }
  s.all.push_back(ReadCondition(node, file));
  return s;
}

// What a DDS topic segment and a ROS 2 name token can both hold: a lower-case
// letter first, then lower-case letters, digits and single '_', at most 63
// characters (the world name becomes rt/<world>/<robot>/..., which must stay
// well inside Cyclone's and ROS's limits).
void CheckTopicName(const std::string& name, const std::string& what, const std::string& file) {
  constexpr size_t kMaxChars = 63;
  const bool ok =
      !name.empty() && name.size() <= kMaxChars && name[0] >= 'a' && name[0] <= 'z' &&
      name.find_first_not_of("abcdefghijklmnopqrstuvwxyz0123456789_") == std::string::npos &&
      name.find("__") == std::string::npos && name.back() != '_';
  SAIL_THROW_UNLESS(ok, "world '" << file << "': " << what << " name '"
                                  << (name.size() > 80 ? name.substr(0, 80) + "..." : name) << "' ("
                                  << name.size()
                                  << " characters) must be 1 to 63 lower-case letters, digits "
                                     "and single '_', starting with a letter and not ending in "
                                     "'_' (it names DDS topics and ROS 2 names)");
}

// root[key] as a list (absent or null: empty); a map or scalar in its place
// is refused instead of being iterated as pairs.
YAML::Node List(const YAML::Node& root, const std::string& key, const std::string& file) {
  const YAML::Node n = root[key];
  if (!n || n.IsNull()) return YAML::Node(YAML::NodeType::Sequence);
  SAIL_THROW_UNLESS(n.IsSequence(), Where(file, n) << ": '" << key
                                                   << "' must be a list ('- name: ...' per "
                                                      "entry), got a "
                                                   << (n.IsMap() ? "map" : "single value"));
  return n;
}

template <typename T>
void CheckUniqueNames(const std::vector<T>& items, const char* what, const std::string& file,
                      std::set<std::string>* seen) {
  for (const auto& item : items) {
    CheckTopicName(item.name, what, file);
    SAIL_THROW_UNLESS(seen->insert(item.name).second,
                      "world '" << file << "': name '" << item.name << "' is used twice");
  }
}

}  // namespace

std::vector<std::string> BuiltinWorlds() {
  std::vector<std::string> names;
  const fs::path root = DataPath("worlds");
  if (!fs::is_directory(root)) return names;
  for (const auto& entry : fs::directory_iterator(root))
    if (entry.path().extension() == ".yaml") names.push_back(entry.path().stem().string());
  std::sort(names.begin(), names.end());
  return names;
}

namespace {

// A success condition's "<articulation>/<joint>" (joint) or
// "<articulation>/<link>" (frame) names something the world has.
// `urdfs`: each articulation's parsed URDF, in world order.
void CheckArticulated(const WorldSpec& w, const std::vector<robots::Urdf>& urdfs,
                      const std::string& qualified, bool joint, const std::string& file) {
  const char* what = joint ? "joint" : "link";
  const auto [name, part] = SplitArticulated(qualified);
  const int index = IndexOfName(w.articulations, name);
  SAIL_THROW_UNLESS(index >= 0 && !part.empty(),
                    "world '" << file << "': success names " << what << " '" << qualified
                              << "'; write <articulation>/<" << what << "> with one of the "
                              << "articulations: " << ArticulationNames(w));
  const robots::Urdf& urdf = urdfs[static_cast<size_t>(index)];
  const bool found =
      joint ? urdf.model->getJoint(part) != nullptr : urdf.model->getLink(part) != nullptr;
  SAIL_THROW_UNLESS(found, "world '" << file << "': success names " << what << " '" << qualified
                                     << "', but articulation '" << name << "' ('" << urdf.path
                                     << "') has no " << what << " '" << part << "'");
}

// A strip of marks lies on its board's top face wherever the seed puts it,
// and is wiped by a box object. A corner lies farthest out along a board
// axis at an extreme of the offsets and either at an end of the turn's
// range or at a turn inside it where the corner points along that axis;
// each is checked.
void CheckMark(const WorldSpec& w, const MarkSpec& m, const std::string& file) {
  const std::string what = "world '" + file + "': marks '" + m.name + "'";
  const int board = IndexOfName(w.scenery, m.board);
  SAIL_THROW_UNLESS(board >= 0,
                    what << " lie on board '" << m.board << "', which is not a scenery body");
  const BodySpec& b = w.scenery[static_cast<size_t>(board)];
  SAIL_THROW_UNLESS(b.shape.kind == ShapeSpec::Kind::kBox && b.pose.linear()(2, 2) > 1 - 1e-9,
                    what << ": board '" << m.board
                         << "' must be a box with its top face horizontal (turned about z only)");
  const int eraser = IndexOfName(w.objects, m.eraser);
  SAIL_THROW_UNLESS(
      eraser >= 0 && w.objects[static_cast<size_t>(eraser)].shape.kind == ShapeSpec::Kind::kBox &&
          !w.objects[static_cast<size_t>(eraser)].soft,
      what << ": eraser '" << m.eraser << "' must be a rigid box object of the world");
  const Eigen::Vector2d mid = (m.start_m + m.end_m) / 2, half_along = (m.end_m - m.start_m) / 2;
  const Eigen::Vector2d half_across =
      Eigen::Vector2d(-half_along.y(), half_along.x()).normalized() * (m.width_m / 2);
  const Eigen::Vector3d half_board = b.shape.box_size_m / 2;
  const double board_yaw = std::atan2(b.pose.linear()(1, 0), b.pose.linear()(0, 0));
  for (double sa : {-1.0, 1.0})
    for (double sc : {-1.0, 1.0}) {
      const Eigen::Vector2d arm = sa * half_along + sc * half_across;  // from the middle
      std::vector<double> yaws = {m.yaw_rad.min, m.yaw_rad.max};
      const double arm_yaw = std::atan2(arm.y(), arm.x()) - board_yaw;
      for (int k = -8; k <= 8; ++k) {  // the arm along +-x or +-y of the board
        const double yaw = k * M_PI / 2 - arm_yaw;
        if (yaw > m.yaw_rad.min && yaw < m.yaw_rad.max) yaws.push_back(yaw);
      }
      for (double dx : {m.x_m.min, m.x_m.max})
        for (double dy : {m.y_m.min, m.y_m.max})
          for (double yaw : yaws) {
            const Eigen::Vector2d corner =
                mid + Eigen::Vector2d(dx, dy) + Eigen::Rotation2Dd(yaw) * arm;
            const Eigen::Vector3d in_board =
                b.pose.inverse() *
                Eigen::Vector3d(corner.x(), corner.y(), b.pose.translation().z());
            SAIL_THROW_UNLESS(std::abs(in_board.x()) <= half_board.x() + 1e-9 &&
                                  std::abs(in_board.y()) <= half_board.y() + 1e-9,
                              what << " leave board '" << m.board << "' at (" << corner.transpose()
                                   << ") when the seed shifts them by (" << dx << ", " << dy
                                   << ") m and turns them by " << yaw << " rad");
          }
    }
}

// LoadWorldSpec's body; the wrapper names the file in foreign exceptions.
WorldSpec ReadWorldSpec(const std::string& name_or_path) {
  std::string file = name_or_path;
  const fs::path builtin = fs::path(DataPath("worlds")) / (name_or_path + ".yaml");
  if (name_or_path.find('/') == std::string::npos && fs::exists(builtin)) file = builtin.string();
  SAIL_THROW_UNLESS(fs::exists(file), "unknown world '"
                                          << name_or_path
                                          << "': not a built-in world (see 'sail server "
                                             "--list-worlds') and no such file");
  const YAML::Node root = yaml::LoadFile(file, "world");
  yaml::CheckKeys(root,
                  {"name", "physics", "t_max_s", "floor_z_m", "scenery", "robots", "objects",
                   "articulations", "cloths", "marks", "cameras", "success"},
                  file, "world");
  WorldSpec w;
  w.file = file;
  w.name = Get<std::string>(root, "name", file);
  CheckTopicName(w.name, "world", file);
  if (const YAML::Node p = root["physics"]) {
    yaml::CheckKeys(p, {"dt_s", "solver_iterations", "control_period_ticks", "gravity_m_s2"}, file,
                    "physics");
    w.physics.dt_s = GetOr<double>(p, "dt_s", file, w.physics.dt_s);
    w.physics.solver_iterations =
        GetOr<int>(p, "solver_iterations", file, w.physics.solver_iterations);
    w.physics.control_period_ticks =
        GetOr<int>(p, "control_period_ticks", file, w.physics.control_period_ticks);
    SAIL_THROW_UNLESS(w.physics.dt_s > 0 && w.physics.dt_s <= 0.01,
                      Where(file, p) << ": dt_s must be in (0, 0.01]");
    SAIL_THROW_UNLESS(w.physics.control_period_ticks >= 1 && w.physics.control_period_ticks <= 1000,
                      Where(file, p) << ": control_period_ticks must be in 1..1000, got "
                                     << w.physics.control_period_ticks);
    SAIL_THROW_UNLESS(w.physics.solver_iterations >= 1 && w.physics.solver_iterations <= 10000,
                      Where(file, p) << ": solver_iterations must be in 1..10000, got "
                                     << w.physics.solver_iterations);
    if (p["gravity_m_s2"]) {
      w.physics.gravity_m_s2 = yaml::GetVector(p, "gravity_m_s2", file, 3);
      // A planet's gravity, not a typo (cm/s^2) or a corrupt number.
      SAIL_THROW_UNLESS(
          w.physics.gravity_m_s2.allFinite() && w.physics.gravity_m_s2.norm() <= 100,
          Where(file, p["gravity_m_s2"])
              << ": gravity_m_s2 must be finite with a magnitude of at most 100 m/s^2, "
                 "got ["
              << w.physics.gravity_m_s2.transpose() << "]");
    }
  }
  w.t_max_s = GetOr<double>(root, "t_max_s", file, w.t_max_s);
  InRange(w.t_max_s, 1e-3, 86400, "world '" + file + "'", "t_max_s");
  w.floor_z_m = InRange(GetOr<double>(root, "floor_z_m", file, w.floor_z_m), -kMaxWorldOffset_m,
                        kMaxWorldOffset_m, "world '" + file + "'", "floor_z_m");
  for (const auto& n : List(root, "scenery", file)) {
    yaml::CheckKeys(n, kBodyKeys, file, "scenery");
    BodySpec b;
    ReadBody(n, file, &b);
    w.scenery.push_back(b);
  }
  yaml::Require(root, "robots", file);
  for (const auto& n : List(root, "robots", file)) w.robots.push_back(ReadRobot(n, file));
  for (const auto& n : List(root, "objects", file)) w.objects.push_back(ReadObject(n, file));
  for (const auto& n : List(root, "articulations", file))
    w.articulations.push_back(ReadArticulation(n, file));
  for (const auto& n : List(root, "cloths", file)) w.cloths.push_back(ReadCloth(n, file));
  for (const auto& n : List(root, "marks", file)) w.marks.push_back(ReadMark(n, file));
  for (const auto& n : List(root, "cameras", file)) w.cameras.push_back(ReadCamera(n, file));
  if (root["success"]) w.success = ReadSuccess(root["success"], file);

  std::set<std::string> names;
  CheckUniqueNames(w.robots, "robot", file, &names);
  CheckUniqueNames(w.objects, "object", file, &names);
  CheckUniqueNames(w.scenery, "scenery body", file, &names);
  CheckUniqueNames(w.articulations, "articulation", file, &names);
  CheckUniqueNames(w.cloths, "cloth", file, &names);
  CheckUniqueNames(w.marks, "marks", file, &names);
  SAIL_THROW_UNLESS(static_cast<int>(w.marks.size()) <= kMaxMarks,
                    "world '" << file << "': " << w.marks.size() << " marks, more than the "
                              << kMaxMarks << " a world may have");
  for (const auto& m : w.marks) CheckMark(w, m, file);
  SAIL_THROW_UNLESS(static_cast<int>(w.cloths.size()) <= kMaxCloths,
                    "world '" << file << "': " << w.cloths.size() << " cloths, more than the "
                              << kMaxCloths << " a world may have");
  SAIL_THROW_UNLESS(static_cast<int>(w.articulations.size()) <= kMaxArticulations,
                    "world '" << file << "': " << w.articulations.size()
                              << " articulations, more than the " << kMaxArticulations
                              << " a world may have");
  CheckDeformableStiffness(w, file);
  std::vector<robots::Urdf> urdfs;
  for (const auto& a : w.articulations) urdfs.push_back(CheckArticulation(a, file));
  std::set<std::string> cameras;
  CheckUniqueNames(w.cameras, "camera", file, &cameras);
  SAIL_THROW_UNLESS(!w.robots.empty(), "world '" << file << "': needs at least one robot");
  for (const auto& c : w.success.all) {
    if (!c.joint.empty()) CheckArticulated(w, urdfs, c.joint, /*joint=*/true, file);
    if (!c.frame.empty()) CheckArticulated(w, urdfs, c.frame, /*joint=*/false, file);
    for (const auto& [a, b] : c.corner_pairs)
      for (const std::string& corner : {a, b}) {
        const auto [cloth, name] = SplitArticulated(corner);
        const ClothSpec* spec = FindCloth(w, cloth);
        SAIL_THROW_UNLESS(spec != nullptr && ClothCornerNode(*spec, name) >= 0,
                          "world '" << file << "': folded names '" << corner
                                    << "'; write <cloth>/<c00|c10|c01|c11> with a cloth of the "
                                       "world");
      }
    SAIL_THROW_UNLESS(
        c.mark.empty() || FindMark(w, c.mark) != nullptr,
        "world '" << file << "': wiped names marks '" << c.mark << "', which are not in marks");
    for (const auto& o : c.objects) {
      SAIL_THROW_UNLESS(IndexOfName(w.objects, o) >= 0, "world '"
                                                            << file << "': success names object '"
                                                            << o << "', which is not in objects");
    }
  }
  for (const auto& c : w.cameras) {
    SAIL_THROW_UNLESS(c.attach_robot.empty() || FindRobot(w, c.attach_robot) != nullptr,
                      "world '" << file << "': camera '" << c.name
                                << "' attaches to unknown robot '" << c.attach_robot << "'");
  }
  return w;
}

}  // namespace

WorldSpec LoadWorldSpec(const std::string& name_or_path) {
  try {
    return ReadWorldSpec(name_or_path);
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    // yaml-cpp, iostreams and the standard library throw their own types;
    // the caller learns which file was being read.
    SAIL_THROW("world '" << name_or_path << "' could not be read: " << e.what());
  }
}

namespace {

template <typename T>
const T* FindNamed(const std::vector<T>& items, const std::string& name) {
  const int i = IndexOfName(items, name);
  return i < 0 ? nullptr : &items[static_cast<size_t>(i)];
}

// The items' names as "a, b", "none" without any.
template <typename T>
std::string NamesOf(const std::vector<T>& items) {
  std::vector<std::string> names;
  for (const T& item : items) names.push_back(item.name);
  return names.empty() ? "none" : Join(names);
}

}  // namespace

const CameraSpec* FindCamera(const WorldSpec& spec, const std::string& name) {
  return FindNamed(spec.cameras, name);
}
std::string CameraNames(const WorldSpec& spec) { return NamesOf(spec.cameras); }
const RobotSpec* FindRobot(const WorldSpec& spec, const std::string& name) {
  return FindNamed(spec.robots, name);
}
std::string RobotNames(const WorldSpec& spec) { return NamesOf(spec.robots); }
const ClothSpec* FindCloth(const WorldSpec& spec, const std::string& name) {
  return FindNamed(spec.cloths, name);
}
const MarkSpec* FindMark(const WorldSpec& spec, const std::string& name) {
  return FindNamed(spec.marks, name);
}
const ArticulationSpec* FindArticulation(const WorldSpec& spec, const std::string& name) {
  return FindNamed(spec.articulations, name);
}
std::string ArticulationNames(const WorldSpec& spec) { return NamesOf(spec.articulations); }

int ClothCornerNode(const ClothSpec& cloth, const std::string& corner) {
  const int nx = cloth.nodes[0], ny = cloth.nodes[1];
  if (corner == "c00") return 0;
  if (corner == "c10") return nx - 1;
  if (corner == "c01") return (ny - 1) * nx;
  if (corner == "c11") return nx * ny - 1;
  return -1;
}

std::pair<std::string, std::string> SplitArticulated(const std::string& qualified) {
  const size_t slash = qualified.find('/');
  if (slash == std::string::npos) return {qualified, ""};
  return {qualified.substr(0, slash), qualified.substr(slash + 1)};
}

Eigen::Vector3d GravityInBase(const WorldSpec& world, const RobotSpec& robot) {
  return GravityInBase(robot.base_pose, world.physics.gravity_m_s2);
}

Eigen::Vector3d GravityInBase(const Eigen::Isometry3d& base_pose,
                              const Eigen::Vector3d& gravity_world_m_s2) {
  return base_pose.linear().transpose() * gravity_world_m_s2;
}

}  // namespace sail::worlds
