#include "sail/server/sim_world.h"

#include <BulletCollision/CollisionShapes/btBoxShape.h>
#include <BulletDynamics/Dynamics/btRigidBody.h>
#include <BulletDynamics/Featherstone/btMultiBodyDynamicsWorld.h>
#include <BulletDynamics/Featherstone/btMultiBodyLinkCollider.h>

#include <algorithm>
#include <cstring>
#include <random>

#include "bullet_convert.h"
#include "cloth.h"
#include "marks.h"
#include "sail/common/check.h"
#include "sail/server/shapes.h"
#include "soft_body.h"

namespace sail::server {
namespace {

constexpr double kMargin_m = 0.001;

// Uniform doubles from a 64-bit Mersenne twister, computed here rather than
// by std::uniform_real_distribution so the draws are the same everywhere.
class EpisodeRng {
 public:
  explicit EpisodeRng(uint64_t seed) : engine_(seed) {}
  double Uniform(double lo, double hi) {
    const double u = static_cast<double>(engine_() >> 11) * 0x1.0p-53;
    return lo + (hi - lo) * u;
  }
  double Uniform(const worlds::Range& r) { return Uniform(r.min, r.max); }

 private:
  std::mt19937_64 engine_;
};

struct Body {
  BuiltShape shape;
  std::unique_ptr<btRigidBody> rigid;
};

std::unique_ptr<btRigidBody> MakeRigidBody(const worlds::BodySpec& spec, double mass,
                                           const BuiltShape& shape, const Eigen::Isometry3d& pose) {
  const btVector3 inertia =
      mass > 0 ? btVector3(shape.inertia_diag_per_kg.x(), shape.inertia_diag_per_kg.y(),
                           shape.inertia_diag_per_kg.z()) *
                     mass
               : btVector3(0, 0, 0);
  btRigidBody::btRigidBodyConstructionInfo info(mass, nullptr, shape.shape, inertia);
  info.m_startWorldTransform = ToBt(pose * shape.object_to_com);
  info.m_friction = spec.friction;
  info.m_rollingFriction = spec.rolling_friction;
  info.m_spinningFriction = spec.rolling_friction;
  info.m_restitution = spec.restitution;
  auto body = std::make_unique<btRigidBody>(info);
  body->setActivationState(DISABLE_DEACTIVATION);  // sleeping would break reproducibility
  return body;
}

// Whether `o` is a link of one of the robots (not of an articulation).
bool IsRobotLink(const btCollisionObject* o, const std::vector<const btMultiBody*>& robots) {
  const btMultiBodyLinkCollider* link = btMultiBodyLinkCollider::upcast(o);
  return link != nullptr &&
         std::find(robots.begin(), robots.end(), link->m_multiBody) != robots.end();
}

// Marks every object that a robot link touches (a contact point closer than
// 1 mm in the collision pairs of the last step).
void MarkRobotContacts(btMultiBodyDynamicsWorld* w, const std::vector<Body>& objects,
                       const std::vector<const btMultiBody*>& robots, std::vector<bool>* touched) {
  touched->assign(objects.size(), false);
  btDispatcher* d = w->getDispatcher();
  for (int m = 0; m < d->getNumManifolds(); ++m) {
    const btPersistentManifold* pm = d->getManifoldByIndexInternal(m);
    const btCollisionObject *a = pm->getBody0(), *b = pm->getBody1();
    const bool a_robot = IsRobotLink(a, robots);
    const bool b_robot = IsRobotLink(b, robots);
    if (a_robot == b_robot) continue;
    const btCollisionObject* other = a_robot ? b : a;
    bool near = false;
    for (int p = 0; p < pm->getNumContacts() && !near; ++p)
      near = pm->getContactPoint(p).getDistance() < 0.001;
    if (!near) continue;
    for (size_t i = 0; i < objects.size(); ++i)
      if (objects[i].rigid.get() == other) (*touched)[i] = true;
  }
}

// A gripper's pinch on a deformable (a Cloth or a SoftBody): while it pins
// `held`, commanded open past its fingers' gap it lets them go. True when
// it pins nothing and is closing, so the caller may look for nodes to pin.
bool ReleaseOrClosing(const SimRobot& robot, DeformableBody* body, std::vector<int>* held) {
  const double gap = robot.finger_gap_m(), command = robot.gripper_command().width_m;
  if (!held->empty()) {
    if (command > gap + 0.005) {
      body->Release(*held);
      held->clear();
    }
    return false;
  }
  return command < 0.005 || command + 0.002 < gap;
}

}  // namespace

// What a success predicate reads of the articulations, resolved to indices.
struct JointRead {
  int articulation = 0, joint = 0;
};
struct FrameRead {
  int articulation = 0;
  std::string link;
};
struct CornerRead {
  int cloth = 0, node = 0;
};
struct MarkRead {
  int mark = 0;
};

struct SimWorld::Scene {
  std::unique_ptr<PhysicsWorld> physics;
  std::vector<Body> scenery, objects;
  std::unique_ptr<btCollisionShape> floor_shape;
  std::unique_ptr<btRigidBody> floor;
  std::vector<std::unique_ptr<SimRobot>> robots;
  std::vector<const btMultiBody*> robot_bodies;  // to tell robot links from articulations'
  std::vector<std::unique_ptr<UrdfMultibody>> articulations;
  std::unique_ptr<DeformableForces> deformable_forces;  // deformable worlds only
  std::vector<Cloth> cloths;
  std::vector<Marks> marks;  // after the bodies they name, which they point at
  std::vector<std::vector<std::vector<int>>> held;  // [cloth][robot]: nodes its fingers pin
  // [object]: its soft body, null for a rigid object (whose Body has it).
  std::vector<std::unique_ptr<SoftBody>> soft;
  std::vector<std::vector<std::vector<int>>> soft_held;  // [object][robot]: nodes pinned
  std::vector<Eigen::Vector4d> object_colors;
  std::vector<JointRead> joint_reads;
  std::vector<FrameRead> frame_reads;
  std::vector<CornerRead> corner_reads;
  std::vector<MarkRead> mark_reads;

  ~Scene() {
    // Cloths and soft objects first (their anchors point at the fingers'
    // colliders), then robots and articulations (they remove their
    // multibodies), then the rigid bodies. A scene whose physics world
    // failed to build has nothing to remove.
    cloths.clear();
    soft.clear();
    robots.clear();
    articulations.clear();
    if (!physics) return;
    auto* w = physics->world();
    for (auto* list : {&objects, &scenery})
      for (auto& b : *list)
        if (b.rigid) w->removeRigidBody(b.rigid.get());
    if (floor) w->removeRigidBody(floor.get());
  }
};

SimWorld::SimWorld(worlds::WorldSpec spec) : spec_(std::move(spec)) {
  for (const worlds::ArticulationSpec& a : spec_.articulations)
    articulation_urdfs_.push_back(robots::LoadUrdf(a.urdf_path));
  success_ = MakeSuccessPredicate(spec_);
  Reset(0);
  // A camera on a link its robot lacks is refused here, at load, not when
  // the first frame renders on the server's tick thread.
  for (const worlds::CameraSpec& c : spec_.cameras) {
    if (c.attach_robot.empty()) continue;
    const SimRobot& r = robot(RobotIndex(c.attach_robot));
    try {
      r.LinkPose(c.attach_link);
    } catch (const Error&) {
      SAIL_THROW("world '" << spec_.file << "': camera '" << c.name << "' attaches to link '"
                           << c.attach_link << "', which robot '" << c.attach_robot
                           << "' does not have");
    }
  }
}

SimWorld::~SimWorld() = default;

void SimWorld::Reset(uint64_t seed) {
  scene_.reset();
  auto scene = std::make_unique<Scene>();
  PhysicsConfig physics;
  physics.dt_s = spec_.physics.dt_s;
  physics.solver_iterations = spec_.physics.solver_iterations;
  physics.gravity_m_s2 = spec_.physics.gravity_m_s2;
  physics.deformable =
      !spec_.cloths.empty() || std::any_of(spec_.objects.begin(), spec_.objects.end(),
                                           [](const worlds::ObjectSpec& o) { return o.soft; });
  scene->physics = std::make_unique<PhysicsWorld>(physics);
  btMultiBodyDynamicsWorld* w = scene->physics->world();
  if (physics.deformable)
    scene->deformable_forces = std::make_unique<DeformableForces>(
        scene->physics->deformable_world(), spec_.physics.gravity_m_s2);

  // Floor and fixed scenery. The floor is a large thin box, not an infinite
  // plane: a plane's AABB overlaps everything, so every body would be tested
  // against it every step.
  const double half = 0.05;
  scene->floor_shape = std::make_unique<btBoxShape>(btVector3(10.0, 10.0, half));
  scene->floor = std::make_unique<btRigidBody>(0.0, nullptr, scene->floor_shape.get());
  scene->floor->setWorldTransform(
      btTransform(btQuaternion::getIdentity(), btVector3(0, 0, spec_.floor_z_m - half)));
  scene->floor->setFriction(0.8);
  w->addRigidBody(scene->floor.get());
  for (const auto& s : spec_.scenery) {
    Body b;
    b.shape = BuildShape(s.shape, kMargin_m);
    b.rigid = MakeRigidBody(s, 0.0, b.shape, s.pose);
    w->addRigidBody(b.rigid.get());
    scene->scenery.push_back(std::move(b));
  }

  // Objects, randomised from the seed. Every object draws the same number of
  // values whatever its ranges, so one object's ranges never shift another's.
  EpisodeRng rng(seed);
  std::vector<Eigen::Isometry3d> poses;
  std::vector<double> masses;
  for (const auto& o : spec_.objects) {
    const auto& r = o.randomize;
    Eigen::Isometry3d pose = o.pose;
    // Named draws, z, y, x (the order GCC gave the arguments of the first
    // version, whose datasets and scenarios these seeds reproduce).
    const double dz = rng.Uniform(r.z_m);
    const double dy = rng.Uniform(r.y_m);
    const double dx = rng.Uniform(r.x_m);
    const Eigen::Vector3d offset(dx, dy, dz);
    const double yaw = rng.Uniform(r.yaw_rad);
    const double mass_scale = rng.Uniform(r.mass_scale);
    Eigen::Vector4d color = o.color_rgba;
    for (int c = 0; c < 3; ++c)
      color[c] = std::clamp(color[c] + rng.Uniform(-r.color_jitter, r.color_jitter), 0.0, 1.0);
    pose.translation() += offset;
    pose.linear() =
        Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix() * pose.linear();
    poses.push_back(pose);
    masses.push_back(o.mass_kg * mass_scale);
    scene->object_colors.push_back(color);
  }
  // Swap groups: objects of a group trade their (randomised) positions.
  std::vector<std::string> groups;
  for (const auto& o : spec_.objects)
    if (!o.randomize.swap_group.empty() &&
        std::find(groups.begin(), groups.end(), o.randomize.swap_group) == groups.end())
      groups.push_back(o.randomize.swap_group);
  for (const auto& g : groups) {
    std::vector<size_t> members;
    for (size_t i = 0; i < spec_.objects.size(); ++i)
      if (spec_.objects[i].randomize.swap_group == g) members.push_back(i);
    for (size_t k = members.size(); k > 1; --k) {  // Fisher-Yates on the positions
      const auto j = static_cast<size_t>(rng.Uniform(0.0, static_cast<double>(k)));
      const Eigen::Vector3d a = poses[members[k - 1]].translation();
      poses[members[k - 1]].translation() = poses[members[std::min(j, k - 1)]].translation();
      poses[members[std::min(j, k - 1)]].translation() = a;
    }
  }
  for (size_t i = 0; i < spec_.objects.size(); ++i) {
    Body b;
    if (spec_.objects[i].soft) {  // built after every draw of the seed, below
      scene->objects.push_back(std::move(b));
      continue;
    }
    b.shape = BuildShape(spec_.objects[i].shape, kMargin_m);
    b.rigid = MakeRigidBody(spec_.objects[i], masses[i], b.shape, poses[i]);
    w->addRigidBody(b.rigid.get());
    scene->objects.push_back(std::move(b));
  }

  // Robots at their initial configuration.
  for (const auto& r : spec_.robots) {
    auto robot = std::make_unique<SimRobot>(r.name, r.robot, r.base_pose, scene->physics.get());
    const Eigen::VectorXd q = r.initial_q_rad ? *r.initial_q_rad : robot->description().home_q_rad;
    const double width = r.initial_gripper_width_m < 0 ? robot->description().gripper.max_width_m
                                                       : r.initial_gripper_width_m;
    robot->Reset(q, width);
    scene->robot_bodies.push_back(robot->multibody().multibody());
    scene->robots.push_back(std::move(robot));
  }

  // Articulated fixtures, their joints at the listed starts plus offsets
  // drawn after every object's, so adding an articulation never moves the
  // objects of a seed. Joint friction is a velocity motor held at zero.
  for (size_t i = 0; i < spec_.articulations.size(); ++i) {
    const worlds::ArticulationSpec& a = spec_.articulations[i];
    UrdfMultibodyOptions options;
    options.base_pose = a.base_pose;
    options.contact_friction = a.friction;
    options.static_base = true;
    auto body = std::make_unique<UrdfMultibody>(articulation_urdfs_[i], w, options);
    Eigen::VectorXd q = Eigen::VectorXd::Zero(body->num_joints());
    for (const worlds::ArticulationJointSpec& j : a.joints)
      q[body->JointIndex(j.joint)] = j.initial + rng.Uniform(j.randomize);
    body->SetJointPositions(q);
    for (int j = 0; j < body->num_joints(); ++j)
      if (body->joint_friction()[j] > 0)
        body->SetJointMotor(j, 0.0, 0.0, body->joint_friction()[j], spec_.physics.dt_s, 0.0);
    scene->articulations.push_back(std::move(body));
  }
  // Cloths, flat at their (randomised) poses; their draws come after the
  // articulations', so adding a cloth moves nothing else of a seed.
  for (const worlds::ClothSpec& c : spec_.cloths) {
    const double dy = rng.Uniform(c.y_m);  // y before x, as for the marks
    const double dx = rng.Uniform(c.x_m);
    const Eigen::Vector3d offset(dx, dy, 0.0);
    const double yaw = rng.Uniform(c.yaw_rad);
    Eigen::Isometry3d pose = c.pose;
    pose.linear() =
        Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix() * pose.linear();
    pose.translation() += offset;
    scene->cloths.emplace_back(c, pose, scene->deformable_forces.get());
    scene->held.emplace_back(spec_.robots.size());
  }
  // Marks, every cell marked, on their boards; drawn after the cloths'.
  for (const worlds::MarkSpec& m : spec_.marks) {
    // Named draws, y before x (the order GCC gave the arguments of the
    // first version, whose datasets these seeds must reproduce): a
    // constructor's arguments have no order of their own.
    const double dy = rng.Uniform(m.y_m);
    const double dx = rng.Uniform(m.x_m);
    const double yaw = rng.Uniform(m.yaw_rad);
    const Eigen::Vector2d offset(dx, dy);
    const auto board = static_cast<size_t>(worlds::IndexOfName(spec_.scenery, m.board));
    const auto eraser = static_cast<size_t>(worlds::IndexOfName(spec_.objects, m.eraser));
    const worlds::BodySpec& b = spec_.scenery[board];
    const double top_z_m = b.pose.translation().z() + b.shape.box_size_m.z() / 2;
    scene->marks.emplace_back(m, (m.start_m + m.end_m) / 2 + offset, yaw, top_z_m,
                              scene->scenery[board].rigid.get(), scene->objects[eraser].rigid.get(),
                              spec_.objects[eraser].shape.box_size_m / 2,
                              scene->objects[eraser].shape.object_to_com);
  }

  // Soft objects at their (randomised) poses, their lengths and widths
  // scaled by factors drawn after every other draw of the seed, so adding a
  // soft object's shape variation moves nothing else.
  scene->soft.resize(spec_.objects.size());
  scene->soft_held.resize(spec_.objects.size());
  for (size_t i = 0; i < spec_.objects.size(); ++i) {
    const worlds::ObjectSpec& o = spec_.objects[i];
    if (!o.soft) continue;
    const double length_scale = rng.Uniform(o.soft->length_scale);
    const double width_scale = rng.Uniform(o.soft->width_scale);
    const Eigen::Vector3d size =
        o.shape.box_size_m.cwiseProduct(Eigen::Vector3d(length_scale, width_scale, 1.0));
    scene->soft[i] =
        std::make_unique<SoftBody>(o.name, *o.soft, BuildSoftMesh(*o.soft, size), poses[i],
                                   masses[i], o.friction, scene->deformable_forces.get());
    scene->soft_held[i].resize(spec_.robots.size());
  }

  // The articulated joints, frames and cloth corners the success predicate reads.
  auto articulation_index = [this](const std::string& name) {
    const int i = worlds::IndexOfName(spec_.articulations, name);
    SAIL_THROW_UNLESS(i >= 0, "world '" << spec_.file << "': success reads unknown articulation '"
                                        << name << "'");
    return i;
  };
  for (const std::string& qualified : success_->reads().joints) {
    const auto [name, joint] = worlds::SplitArticulated(qualified);
    const int a = articulation_index(name);
    scene->joint_reads.push_back(
        {a, scene->articulations[static_cast<size_t>(a)]->JointIndex(joint)});
  }
  for (const std::string& qualified : success_->reads().frames) {
    const auto [name, link] = worlds::SplitArticulated(qualified);
    scene->frame_reads.push_back({articulation_index(name), link});
  }
  for (const std::string& qualified : success_->reads().corners) {
    const auto [name, corner] = worlds::SplitArticulated(qualified);
    const int cloth = worlds::IndexOfName(spec_.cloths, name);
    const int node =
        cloth < 0 ? -1 : worlds::ClothCornerNode(spec_.cloths[static_cast<size_t>(cloth)], corner);
    SAIL_THROW_UNLESS(node >= 0, "world '" << spec_.file
                                           << "': success reads unknown cloth corner '" << qualified
                                           << "'");
    scene->corner_reads.push_back({cloth, node});
  }
  for (const std::string& name : success_->reads().marks) {
    const int mark = worlds::IndexOfName(spec_.marks, name);
    SAIL_THROW_UNLESS(mark >= 0,
                      "world '" << spec_.file << "': success reads unknown marks '" << name << "'");
    scene->mark_reads.push_back({mark});
  }
  scene_ = std::move(scene);

  status_ = EpisodeStatus{};
  status_.seed = seed;
  status_.t_max_s = spec_.t_max_s;
  TaskView view;
  for (int i = 0; i < num_objects(); ++i) view.object_poses.push_back(object_state(i).pose);
  view.object_velocities_m_s.assign(view.object_poses.size(), Eigen::Vector3d::Zero());
  if (success_->needs_contacts()) view.touched_by_robot.assign(view.object_poses.size(), false);
  FillTaskReads(&view);
  success_->Reset(view);
}

void SimWorld::GraspCloths() {
  // The Franka hand's pads in its tool frame (tool z out of the
  // fingertips): 2.1 cm wide along x, 5.4 cm long ending 9 mm past the tool
  // point, facing each other across y.
  constexpr double kPadHalfWidth_m = 0.0125, kPadFrom_m = -0.045, kPadTo_m = 0.012;
  constexpr double kPinchGap_m = 0.015;  // fingers this close pinch what lies between them
  for (size_t c = 0; c < scene_->cloths.size(); ++c) {
    Cloth& cloth = scene_->cloths[c];
    for (size_t r = 0; r < scene_->robots.size(); ++r) {
      SimRobot& robot = *scene_->robots[r];
      std::vector<int>& held = scene_->held[c][r];
      if (!ReleaseOrClosing(robot, &cloth, &held)) continue;
      const double gap = robot.finger_gap_m();
      if (gap > kPinchGap_m) continue;
      const Eigen::Isometry3d to_tool = robot.State().ee_pose.inverse();
      for (int n = 0; n < cloth.num_nodes(); ++n) {
        const Eigen::Vector3d p = to_tool * cloth.NodePosition(n);
        if (std::abs(p.x()) <= kPadHalfWidth_m && std::abs(p.y()) <= gap / 2 + 0.005 &&
            p.z() >= kPadFrom_m && p.z() <= kPadTo_m)
          held.push_back(n);
      }
      btMultiBodyLinkCollider* finger = robot.multibody().LinkCollider(robot.FingerLinks().at(0));
      for (int n : held) cloth.Anchor(n, finger);
    }
  }
}

void SimWorld::GraspSoftObjects() {
  constexpr double kTouch_m = 0.004;  // a node this close to a finger's inner face touches it
  for (size_t i = 0; i < scene_->soft.size(); ++i) {
    SoftBody* body = scene_->soft[i].get();
    if (body == nullptr) continue;
    for (size_t r = 0; r < scene_->robots.size(); ++r) {
      SimRobot& robot = *scene_->robots[r];
      std::vector<int>& held = scene_->soft_held[i][r];
      if (!ReleaseOrClosing(robot, body, &held)) continue;
      // The fingers' collision boxes in the tool frame (the fingers close
      // along tool y): the pads' inner faces, and where they overlap in x
      // and z.
      const Eigen::Isometry3d to_tool = robot.State().ee_pose.inverse();
      const btTransform to_tool_bt = ToBt(to_tool);
      struct Finger {
        btMultiBodyLinkCollider* collider;
        btVector3 min, max;
      };
      std::vector<Finger> fingers;
      for (const std::string& link : robot.FingerLinks()) {
        Finger f{robot.multibody().LinkCollider(link), {}, {}};
        if (f.collider == nullptr) continue;  // a finger without collision geometry grasps nothing
        f.collider->getCollisionShape()->getAabb(to_tool_bt * f.collider->getWorldTransform(),
                                                 f.min, f.max);
        fingers.push_back(f);
      }
      if (fingers.size() != 2) continue;
      if (fingers[0].min.y() < fingers[1].min.y()) std::swap(fingers[0], fingers[1]);
      const Finger &plus = fingers[0], &minus = fingers[1];  // at +y and -y of the tool
      const double x0 = std::max(plus.min.x(), minus.min.x()),
                   x1 = std::min(plus.max.x(), minus.max.x());
      const double z0 = std::max(plus.min.z(), minus.min.z()),
                   z1 = std::min(plus.max.z(), minus.max.z());
      std::vector<int> at_plus, at_minus;
      for (int n = 0; n < body->num_nodes(); ++n) {
        const Eigen::Vector3d p = to_tool * body->NodePosition(n);
        if (p.x() < x0 || p.x() > x1 || p.z() < z0 || p.z() > z1) continue;
        if (std::abs(p.y() - plus.min.y()) <= kTouch_m)
          at_plus.push_back(n);
        else if (std::abs(p.y() - minus.max.y()) <= kTouch_m)
          at_minus.push_back(n);
      }
      if (at_plus.empty() || at_minus.empty()) continue;
      for (int n : at_plus) body->Anchor(n, plus.collider);
      for (int n : at_minus) body->Anchor(n, minus.collider);
      held = at_plus;
      held.insert(held.end(), at_minus.begin(), at_minus.end());
    }
  }
}

void SimWorld::FillTaskReads(TaskView* view) const {
  view->joint_positions.clear();
  for (const JointRead& r : scene_->joint_reads)
    view->joint_positions.push_back(
        scene_->articulations[static_cast<size_t>(r.articulation)]->JointPositions()[r.joint]);
  view->frame_poses.clear();
  for (const FrameRead& r : scene_->frame_reads)
    view->frame_poses.push_back(ArticulationLinkPose(r.articulation, r.link));
  view->corner_positions.clear();
  view->corner_velocities_m_s.clear();
  view->corner_cloth_held.clear();
  for (const CornerRead& r : scene_->corner_reads) {
    const auto c = static_cast<size_t>(r.cloth);
    view->corner_positions.push_back(scene_->cloths[c].NodePosition(r.node));
    view->corner_velocities_m_s.push_back(scene_->cloths[c].NodeVelocity(r.node));
    bool held = false;
    for (const std::vector<int>& nodes : scene_->held[c]) held = held || !nodes.empty();
    view->corner_cloth_held.push_back(held);
  }
  view->mark_remaining.clear();
  for (const MarkRead& r : scene_->mark_reads)
    view->mark_remaining.push_back(
        scene_->marks[static_cast<size_t>(r.mark)].state().remaining_fraction());
}

void SimWorld::Step() {
  // Apply: robots' torques and servos, articulations' passive joint damping.
  for (auto& r : scene_->robots) r->PreStep(spec_.physics.dt_s);
  for (auto& a : scene_->articulations)
    a->AddJointTorques(-a->joint_damping().cwiseProduct(a->JointVelocities()));
  // Grasp: fingers pinching a cloth pin the nodes between them.
  GraspCloths();
  GraspSoftObjects();
  // Integrate one fixed step.
  scene_->physics->Step();
  // Wipe: an eraser pressing on its board's marks wipes the cells under it.
  for (Marks& m : scene_->marks) m.Wipe(scene_->physics->world()->getDispatcher(), dt_s());
  status_.tick = scene_->physics->steps();
  status_.time_s = scene_->physics->time_s();
  TaskView view;
  for (size_t i = 0; i < scene_->objects.size(); ++i) {
    if (const SoftBody* soft = scene_->soft[i].get()) {
      view.object_poses.push_back(soft->FittedPose());
      view.object_velocities_m_s.push_back(soft->FittedTwist().head<3>());
      continue;
    }
    const Body& b = scene_->objects[i];
    view.object_poses.push_back(ToEigen(b.rigid->getWorldTransform()) *
                                b.shape.object_to_com.inverse());
    const btVector3& v = b.rigid->getLinearVelocity();
    view.object_velocities_m_s.emplace_back(v.x(), v.y(), v.z());
  }
  if (success_->needs_contacts()) {
    MarkRobotContacts(scene_->physics->world(), scene_->objects, scene_->robot_bodies,
                      &view.touched_by_robot);
    // A soft object is touched while a gripper holds it or a robot link
    // touches its nodes or faces.
    for (size_t i = 0; i < scene_->soft_held.size(); ++i) {
      for (const std::vector<int>& nodes : scene_->soft_held[i])
        if (!nodes.empty()) view.touched_by_robot[i] = true;
      const auto& robots = scene_->robot_bodies;
      if (scene_->soft[i] && !view.touched_by_robot[i])
        view.touched_by_robot[i] = scene_->soft[i]->Touches(
            [&robots](const btCollisionObject* o) { return IsRobotLink(o, robots); });
    }
  }
  FillTaskReads(&view);
  if (!status_.success && success_->Update(view, spec_.physics.dt_s)) status_.success = true;
  status_.timed_out = !status_.success && status_.time_s >= spec_.t_max_s - 1e-12;
}

long long SimWorld::tick() const { return scene_->physics->steps(); }
double SimWorld::time_s() const { return scene_->physics->time_s(); }
int SimWorld::num_robots() const { return static_cast<int>(scene_->robots.size()); }
SimRobot& SimWorld::robot(int i) { return *scene_->robots.at(static_cast<size_t>(i)); }
const SimRobot& SimWorld::robot(int i) const { return *scene_->robots.at(static_cast<size_t>(i)); }

int SimWorld::RobotIndex(const std::string& name) const {
  std::string known;
  for (int i = 0; i < num_robots(); ++i) {
    if (robot(i).name() == name) return i;
    known += " " + robot(i).name();
  }
  SAIL_THROW("world '" << spec_.name << "' has no robot '" << name << "'; robots:" << known);
}

int SimWorld::num_objects() const { return static_cast<int>(scene_->objects.size()); }

ObjectState SimWorld::object_state(int i) const {
  const Body& b = scene_->objects.at(static_cast<size_t>(i));
  ObjectState s;
  s.name = spec_.objects[static_cast<size_t>(i)].name;
  if (const SoftBody* soft = scene_->soft.at(static_cast<size_t>(i)).get()) {
    s.pose = soft->FittedPose();
    s.twist = soft->FittedTwist();
  } else {
    s.pose = ToEigen(b.rigid->getWorldTransform()) * b.shape.object_to_com.inverse();
    const btVector3 &v = b.rigid->getLinearVelocity(), &w = b.rigid->getAngularVelocity();
    s.twist << v.x(), v.y(), v.z(), w.x(), w.y(), w.z();
  }
  s.color_rgba = scene_->object_colors[static_cast<size_t>(i)];
  return s;
}

int SimWorld::ObjectIndex(const std::string& name) const {
  for (int i = 0; i < num_objects(); ++i)
    if (spec_.objects[static_cast<size_t>(i)].name == name) return i;
  SAIL_THROW("world '" << spec_.name << "' has no object '" << name << "'");
}

int SimWorld::num_articulations() const { return static_cast<int>(scene_->articulations.size()); }

ArticulationState SimWorld::articulation_state(int i) const {
  const UrdfMultibody& a = *scene_->articulations.at(static_cast<size_t>(i));
  ArticulationState s;
  s.name = spec_.articulations[static_cast<size_t>(i)].name;
  s.joint_names = a.joint_names();
  s.q = a.JointPositions();
  s.qd = a.JointVelocities();
  return s;
}

Eigen::Isometry3d SimWorld::ArticulationLinkPose(int i, const std::string& link) const {
  const UrdfMultibody& a = *scene_->articulations.at(static_cast<size_t>(i));
  try {
    return a.LinkPose(link);
  } catch (const Error&) {
    std::string links;
    for (const auto& [name, l] : articulation_urdfs_[static_cast<size_t>(i)].model->links_)
      links += " " + name;
    SAIL_THROW("articulation '" << spec_.articulations[static_cast<size_t>(i)].name
                                << "' has no link '" << link << "'; links:" << links);
  }
}

int SimWorld::num_cloths() const { return static_cast<int>(scene_->cloths.size()); }

ClothState SimWorld::cloth_state(int i) const {
  const worlds::ClothSpec& c = spec_.cloths.at(static_cast<size_t>(i));
  const Cloth& cloth = scene_->cloths.at(static_cast<size_t>(i));
  ClothState s;
  s.name = c.name;
  s.nodes_x = c.nodes[0];
  s.nodes_y = c.nodes[1];
  const int n = cloth.num_nodes();
  s.positions_m.resize(n, 3);
  s.velocities_m_s.resize(n, 3);
  for (int k = 0; k < n; ++k) {
    s.positions_m.row(k) = cloth.NodePosition(k).transpose();
    s.velocities_m_s.row(k) = cloth.NodeVelocity(k).transpose();
  }
  return s;
}

std::vector<ArticulatedJoint> SimWorld::ArticulatedJoints() const {
  std::vector<ArticulatedJoint> out;
  for (int a = 0; a < num_articulations(); ++a) {
    const ArticulationState s = articulation_state(a);
    for (size_t j = 0; j < s.joint_names.size(); ++j)
      out.push_back({s.name + "/" + s.joint_names[j], s.q[static_cast<Eigen::Index>(j)],
                     s.qd[static_cast<Eigen::Index>(j)]});
  }
  return out;
}

std::vector<ClothCorner> SimWorld::ClothCorners() const {
  std::vector<ClothCorner> out;
  for (size_t i = 0; i < spec_.cloths.size(); ++i)
    for (const char* corner : {"c00", "c10", "c01", "c11"}) {
      const int node = worlds::ClothCornerNode(spec_.cloths[i], corner);
      out.push_back({spec_.cloths[i].name + "/" + corner, scene_->cloths[i].NodePosition(node),
                     scene_->cloths[i].NodeVelocity(node)});
    }
  return out;
}

bool SimWorld::object_is_soft(int i) const {
  return scene_->soft.at(static_cast<size_t>(i)) != nullptr;
}

namespace {
const SoftBody& SoftOf(const std::vector<std::unique_ptr<SoftBody>>& soft,
                       const worlds::WorldSpec& spec, int i) {
  const SoftBody* body = soft.at(static_cast<size_t>(i)).get();
  SAIL_THROW_UNLESS(body != nullptr, "object '" << spec.objects.at(static_cast<size_t>(i)).name
                                                << "' of world '" << spec.name
                                                << "' is rigid, not soft");
  return *body;
}
}  // namespace

Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor> SimWorld::soft_node_positions(
    int i) const {
  const SoftBody& body = SoftOf(scene_->soft, spec_, i);
  Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor> p(body.num_nodes(), 3);
  for (int n = 0; n < body.num_nodes(); ++n) p.row(n) = body.NodePosition(n).transpose();
  return p;
}

const std::vector<std::array<int, 3>>& SimWorld::soft_faces(int i) const {
  return SoftOf(scene_->soft, spec_, i).mesh().faces;
}

int SimWorld::num_marks() const { return static_cast<int>(scene_->marks.size()); }

const MarkState& SimWorld::mark_state(int i) const {
  return scene_->marks.at(static_cast<size_t>(i)).state();
}

double SimWorld::mark_press_force_n(int i) const {
  return scene_->marks.at(static_cast<size_t>(i)).last_force_n();
}

std::vector<MarkReading> SimWorld::MarkReadings() const {
  std::vector<MarkReading> out;
  for (const Marks& m : scene_->marks) {
    const MarkState& s = m.state();
    out.push_back({s.name, s.start_m, s.end_m, s.width_m, s.remaining_fraction()});
  }
  return out;
}

const robots::Urdf& SimWorld::articulation_urdf(int i) const {
  return articulation_urdfs_.at(static_cast<size_t>(i));
}

EpisodeStatus SimWorld::status() const { return status_; }

uint64_t SimWorld::StateHash() const {
  uint64_t h = 1469598103934665603ull;
  auto mix = [&h](const double* data, Eigen::Index n) {
    const auto* bytes = reinterpret_cast<const unsigned char*>(data);
    for (size_t i = 0; i < static_cast<size_t>(n) * sizeof(double); ++i) {
      h ^= bytes[i];
      h *= 1099511628211ull;
    }
  };
  for (const auto& r : scene_->robots) {
    const RobotState s = r->State();
    mix(s.q_rad.data(), s.q_rad.size());
    mix(s.qd_rad_s.data(), s.qd_rad_s.size());
    const double w = s.gripper_width_m;
    mix(&w, 1);
  }
  for (int i = 0; i < num_objects(); ++i) {
    const ObjectState s = object_state(i);
    mix(s.pose.matrix().data(), 16);
    mix(s.twist.data(), 6);
  }
  for (int i = 0; i < num_articulations(); ++i) {
    const ArticulationState s = articulation_state(i);
    mix(s.q.data(), s.q.size());
    mix(s.qd.data(), s.qd.size());
  }
  for (int i = 0; i < num_cloths(); ++i) {
    const ClothState s = cloth_state(i);
    mix(s.positions_m.data(), s.positions_m.size());
    mix(s.velocities_m_s.data(), s.velocities_m_s.size());
  }
  for (const auto& soft : scene_->soft) {
    if (!soft) continue;
    for (int n = 0; n < soft->num_nodes(); ++n) {
      const Eigen::Vector3d p = soft->NodePosition(n), v = soft->NodeVelocity(n);
      mix(p.data(), 3);
      mix(v.data(), 3);
    }
  }
  for (const Marks& m : scene_->marks)
    for (uint8_t cell : m.state().marked) {
      h ^= cell;
      h *= 1099511628211ull;
    }
  return h;
}

}  // namespace sail::server
