#include "sail/server/urdf_multibody.h"

#include <BulletCollision/CollisionShapes/btBoxShape.h>
#include <BulletCollision/CollisionShapes/btCompoundShape.h>
#include <BulletCollision/CollisionShapes/btCylinderShape.h>
#include <BulletCollision/CollisionShapes/btSphereShape.h>
#include <BulletDynamics/Featherstone/btMultiBody.h>
#include <BulletDynamics/Featherstone/btMultiBodyDynamicsWorld.h>
#include <BulletDynamics/Featherstone/btMultiBodyGearConstraint.h>
#include <BulletDynamics/Featherstone/btMultiBodyJointLimitConstraint.h>
#include <BulletDynamics/Featherstone/btMultiBodyJointMotor.h>
#include <BulletDynamics/Featherstone/btMultiBodyLinkCollider.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <map>

#include "bullet_convert.h"
#include "sail/common/check.h"

namespace sail::server {
namespace {

using Eigen::Isometry3d;
using Eigen::Matrix3d;
using Eigen::Vector3d;

Isometry3d ToEigen(const urdf::Pose& p) {
  Isometry3d t = Isometry3d::Identity();
  t.linear() =
      Eigen::Quaterniond(p.rotation.w, p.rotation.x, p.rotation.y, p.rotation.z).toRotationMatrix();
  t.translation() = Vector3d(p.position.x, p.position.y, p.position.z);
  return t;
}

// Mass properties accumulated in one reference frame.
struct MassProperties {
  double mass = 0.0;
  Vector3d first_moment = Vector3d::Zero();    // sum m_i c_i
  Matrix3d inertia_origin = Matrix3d::Zero();  // about the frame origin

  void Add(double m, const Vector3d& com, const Matrix3d& inertia_about_com) {
    mass += m;
    first_moment += m * com;
    // parallel-axis theorem
    inertia_origin +=
        inertia_about_com + m * (com.squaredNorm() * Matrix3d::Identity() - com * com.transpose());
  }
  Vector3d com() const { return mass > 0 ? Vector3d(first_moment / mass) : Vector3d::Zero(); }
  Matrix3d InertiaAboutCom() const {
    const Vector3d c = com();
    return inertia_origin - mass * (c.squaredNorm() * Matrix3d::Identity() - c * c.transpose());
  }
};

// One simulated rigid body: a URDF link plus everything fixed to it.
struct Body {
  int index = -1;                                   // multibody link index, -1 = base
  std::string root_link;                            // the link whose joint moves this body
  Isometry3d link_to_com = Isometry3d::Identity();  // root link frame -> principal CoM frame
  MassProperties mass;
  std::vector<std::pair<Isometry3d, const urdf::Collision*>> collisions;  // in root link frame
};

// Where a URDF link sits: its body and the fixed transform from the body's
// root link frame.
struct LinkPlacement {
  int body = 0;  // position in Impl::bodies
  Isometry3d from_root = Isometry3d::Identity();
};

void AddLinkToBody(const urdf::Link& link, const Isometry3d& from_root, Body* body) {
  if (link.inertial) {
    const urdf::Inertial& in = *link.inertial;
    const Isometry3d inertial = from_root * ToEigen(in.origin);
    Matrix3d local;
    local << in.ixx, in.ixy, in.ixz, in.ixy, in.iyy, in.iyz, in.ixz, in.iyz, in.izz;
    body->mass.Add(in.mass, inertial.translation(),
                   inertial.linear() * local * inertial.linear().transpose());
  }
  for (const auto& c : link.collision_array) {
    if (c && c->geometry) body->collisions.emplace_back(from_root * ToEigen(c->origin), c.get());
  }
}

// Principal axes of the body's inertia: Bullet wants a diagonal inertia in
// the link's CoM frame.
void Diagonalize(Body* body, Vector3d* principal) {
  const double min_mass = 1e-6;
  if (body->mass.mass < min_mass)
    body->mass.Add(min_mass, Vector3d::Zero(), Matrix3d::Identity() * 1e-9);
  const Matrix3d inertia = body->mass.InertiaAboutCom();
  Eigen::SelfAdjointEigenSolver<Matrix3d> eig(inertia);
  Matrix3d axes = eig.eigenvectors();
  if (axes.determinant() < 0) axes.col(2) *= -1.0;
  body->link_to_com = Isometry3d::Identity();
  body->link_to_com.linear() = axes;
  body->link_to_com.translation() = body->mass.com();
  *principal = eig.eigenvalues().cwiseMax(1e-9);
}

std::unique_ptr<btCollisionShape> MakePrimitive(const urdf::Geometry& g, const std::string& link,
                                                const std::string& path) {
  switch (g.type) {
    case urdf::Geometry::BOX: {
      const auto& b = static_cast<const urdf::Box&>(g);
      return std::make_unique<btBoxShape>(btVector3(b.dim.x / 2, b.dim.y / 2, b.dim.z / 2));
    }
    case urdf::Geometry::CYLINDER: {
      const auto& c = static_cast<const urdf::Cylinder&>(g);
      return std::make_unique<btCylinderShapeZ>(btVector3(c.radius, c.radius, c.length / 2));
    }
    case urdf::Geometry::SPHERE:
      return std::make_unique<btSphereShape>(static_cast<const urdf::Sphere&>(g).radius);
    default:
      SAIL_THROW("robot description '"
                 << path << "', link '" << link
                 << "': mesh collision geometry is not supported for robots yet; "
                    "use box, cylinder or sphere");
  }
}

}  // namespace

struct UrdfMultibody::Impl {
  btMultiBodyDynamicsWorld* world = nullptr;
  std::unique_ptr<btMultiBody> multibody;
  std::vector<Body> bodies;  // bodies[0] is the base
  std::map<std::string, LinkPlacement> links;
  std::vector<std::string> joint_names;
  std::vector<std::unique_ptr<btCollisionShape>> shapes;
  std::vector<std::unique_ptr<btMultiBodyLinkCollider>> colliders;
  std::map<int, std::unique_ptr<btMultiBodyJointMotor>> motors;
  std::vector<std::unique_ptr<btMultiBodyJointLimitConstraint>> limits;
  std::vector<std::unique_ptr<btMultiBodyGearConstraint>> couplings;
  Eigen::VectorXd damping, friction;
  mutable btAlignedObjectArray<btQuaternion> scratch_q;
  mutable btAlignedObjectArray<btVector3> scratch_m;

  // Depth-first: fixed children join the current body, movable children start a new one.
  void Collect(const urdf::Link& link, int body, const Isometry3d& from_root) {
    links[link.name] = {body, from_root};
    AddLinkToBody(link, from_root, &bodies[static_cast<size_t>(body)]);
    for (const auto& child : link.child_links) {
      const urdf::Joint& j = *child->parent_joint;
      const Isometry3d origin = ToEigen(j.parent_to_joint_origin_transform);
      if (j.type == urdf::Joint::FIXED) {
        Collect(*child, body, from_root * origin);
      } else {
        Body b;
        b.root_link = child->name;
        bodies.push_back(b);
        joint_names.push_back(j.name);
        Collect(*child, static_cast<int>(bodies.size()) - 1, Isometry3d::Identity());
      }
    }
  }

  void UpdateTransforms() {
    multibody->forwardKinematics(scratch_q, scratch_m);
    multibody->updateCollisionObjectWorldTransforms(scratch_q, scratch_m);
  }
};

UrdfMultibody::UrdfMultibody(const robots::Urdf& urdf, btMultiBodyDynamicsWorld* world,
                             const UrdfMultibodyOptions& options)
    : impl_(std::make_unique<Impl>()) {
  SAIL_THROW_UNLESS(world != nullptr, "UrdfMultibody needs a dynamics world");
  Impl& m = *impl_;
  m.world = world;
  const urdf::ModelInterface& model = *urdf.model;
  const auto root = model.getRoot();
  m.bodies.push_back(Body{});
  m.bodies[0].root_link = root->name;
  m.Collect(*root, 0, Isometry3d::Identity());

  // Principal frames and inertias of every body.
  std::vector<Vector3d> principal(m.bodies.size());
  for (size_t b = 0; b < m.bodies.size(); ++b) Diagonalize(&m.bodies[b], &principal[b]);

  const int num_links = static_cast<int>(m.bodies.size()) - 1;
  m.multibody = std::make_unique<btMultiBody>(num_links, m.bodies[0].mass.mass, ToBt(principal[0]),
                                              /*fixedBase=*/true, /*canSleep=*/false);
  m.multibody->setBaseWorldTransform(ToBt(options.base_pose * m.bodies[0].link_to_com));

  // One multibody link per movable joint, parents before children.
  for (int i = 0; i < num_links; ++i) {
    Body& body = m.bodies[static_cast<size_t>(i + 1)];
    body.index = i;
    const auto link = model.getLink(body.root_link);
    const urdf::Joint& j = *link->parent_joint;
    const LinkPlacement& parent = m.links.at(j.parent_link_name);
    const Body& parent_body = m.bodies[static_cast<size_t>(parent.body)];
    // joint frame (= this link's frame at q = 0) in the parent's CoM frame
    const Isometry3d parent_com_to_joint = parent_body.link_to_com.inverse() * parent.from_root *
                                           ToEigen(j.parent_to_joint_origin_transform);
    const Isometry3d com_from_link = body.link_to_com.inverse();
    const Eigen::Quaterniond rot_parent_to_this(com_from_link.linear() *
                                                parent_com_to_joint.linear().transpose());
    const Vector3d axis =
        com_from_link.linear() * Vector3d(j.axis.x, j.axis.y, j.axis.z).normalized();
    const btQuaternion rot(rot_parent_to_this.x(), rot_parent_to_this.y(), rot_parent_to_this.z(),
                           rot_parent_to_this.w());
    const btVector3 pivot_in_parent = ToBt(parent_com_to_joint.translation());
    const btVector3 pivot_to_com = ToBt(-com_from_link.translation());
    const int parent_index = parent_body.index;
    if (j.type == urdf::Joint::PRISMATIC) {
      m.multibody->setupPrismatic(i, body.mass.mass, ToBt(principal[static_cast<size_t>(i + 1)]),
                                  parent_index, rot, ToBt(axis), pivot_in_parent, pivot_to_com,
                                  true);
    } else {
      m.multibody->setupRevolute(i, body.mass.mass, ToBt(principal[static_cast<size_t>(i + 1)]),
                                 parent_index, rot, ToBt(axis), pivot_in_parent, pivot_to_com,
                                 true);
    }
  }
  m.multibody->finalizeMultiDof();
  m.damping = Eigen::VectorXd::Zero(num_links);
  m.friction = Eigen::VectorXd::Zero(num_links);
  for (int i = 0; i < num_links; ++i) {
    const auto& j = *model.getJoint(m.joint_names[static_cast<size_t>(i)]);
    if (j.dynamics) {
      m.damping[i] = j.dynamics->damping;
      m.friction[i] = j.dynamics->friction;
    }
    if (options.joint_limits && j.type != urdf::Joint::CONTINUOUS && j.limits) {
      m.limits.push_back(std::make_unique<btMultiBodyJointLimitConstraint>(
          m.multibody.get(), i, j.limits->lower, j.limits->upper));
    }
  }
  m.multibody->setLinearDamping(0.0);
  m.multibody->setAngularDamping(0.0);
  m.multibody->setUseGyroTerm(true);
  m.multibody->setHasSelfCollision(options.self_collision);
  world->addMultiBody(m.multibody.get());
  for (auto& limit : m.limits) world->addMultiBodyConstraint(limit.get());

  // Colliders: a compound of the URDF primitives per body, in its CoM frame.
  for (Body& body : m.bodies) {
    if (body.collisions.empty()) continue;
    auto compound = std::make_unique<btCompoundShape>();
    for (const auto& [pose, collision] : body.collisions) {
      m.shapes.push_back(MakePrimitive(*collision->geometry, body.root_link, urdf.path));
      m.shapes.back()->setMargin(options.collision_margin_m);
      compound->addChildShape(ToBt(body.link_to_com.inverse() * pose), m.shapes.back().get());
    }
    compound->setMargin(options.collision_margin_m);
    auto collider = std::make_unique<btMultiBodyLinkCollider>(m.multibody.get(), body.index);
    collider->setCollisionShape(compound.get());
    collider->setFriction(options.contact_friction);
    m.shapes.push_back(std::move(compound));
    if (options.static_base && body.index < 0) {
      collider->setCollisionFlags(collider->getCollisionFlags() |
                                  btCollisionObject::CF_STATIC_OBJECT);
      world->addCollisionObject(collider.get(), btBroadphaseProxy::StaticFilter,
                                btBroadphaseProxy::AllFilter ^ btBroadphaseProxy::StaticFilter);
    } else {
      world->addCollisionObject(collider.get(), btBroadphaseProxy::DefaultFilter,
                                btBroadphaseProxy::AllFilter);
    }
    if (body.index < 0) {
      m.multibody->setBaseCollider(collider.get());
    } else {
      m.multibody->getLink(body.index).m_collider = collider.get();
    }
    m.colliders.push_back(std::move(collider));
  }
  m.UpdateTransforms();
}

UrdfMultibody::~UrdfMultibody() {
  for (auto& [joint, motor] : impl_->motors) impl_->world->removeMultiBodyConstraint(motor.get());
  for (auto& limit : impl_->limits) impl_->world->removeMultiBodyConstraint(limit.get());
  for (auto& c : impl_->couplings) impl_->world->removeMultiBodyConstraint(c.get());
  for (auto& collider : impl_->colliders) impl_->world->removeCollisionObject(collider.get());
  impl_->world->removeMultiBody(impl_->multibody.get());
}

int UrdfMultibody::num_joints() const { return static_cast<int>(impl_->joint_names.size()); }
const std::vector<std::string>& UrdfMultibody::joint_names() const { return impl_->joint_names; }

int UrdfMultibody::JointIndex(const std::string& joint) const {
  for (size_t i = 0; i < impl_->joint_names.size(); ++i)
    if (impl_->joint_names[i] == joint) return static_cast<int>(i);
  SAIL_THROW("simulated robot has no movable joint '" << joint << "'");
}

void UrdfMultibody::SetJointPositions(const Eigen::VectorXd& q) {
  SAIL_THROW_UNLESS(q.size() == num_joints(), "SetJointPositions: got "
                                                  << q.size() << " values for " << num_joints()
                                                  << " joints");
  SAIL_THROW_UNLESS(q.allFinite(), "SetJointPositions: positions are not finite");
  for (int i = 0; i < num_joints(); ++i) {
    impl_->multibody->setJointPos(i, q[i]);
    impl_->multibody->setJointVel(i, 0.0);
  }
  impl_->UpdateTransforms();
}

Eigen::VectorXd UrdfMultibody::JointPositions() const {
  Eigen::VectorXd q(num_joints());
  for (int i = 0; i < num_joints(); ++i) q[i] = impl_->multibody->getJointPos(i);
  return q;
}

Eigen::VectorXd UrdfMultibody::JointVelocities() const {
  Eigen::VectorXd qd(num_joints());
  for (int i = 0; i < num_joints(); ++i) qd[i] = impl_->multibody->getJointVel(i);
  return qd;
}

void UrdfMultibody::AddJointTorques(const Eigen::VectorXd& tau) {
  SAIL_THROW_UNLESS(tau.size() == num_joints(), "AddJointTorques: got "
                                                    << tau.size() << " values for " << num_joints()
                                                    << " joints");
  SAIL_THROW_UNLESS(tau.allFinite(), "AddJointTorques: torques are not finite");
  for (int i = 0; i < num_joints(); ++i) impl_->multibody->addJointTorque(i, tau[i]);
}

void UrdfMultibody::SetJointMotor(int joint, double target_q, double target_qd, double max_effort,
                                  double dt_s, double position_gain) {
  SAIL_THROW_UNLESS(joint >= 0 && joint < num_joints(), "SetJointMotor: no joint " << joint);
  SAIL_THROW_UNLESS(
      std::isfinite(target_q) && std::isfinite(target_qd) && max_effort >= 0 && dt_s > 0,
      "SetJointMotor: bad target " << target_q << ", " << target_qd << ", effort " << max_effort
                                   << ", dt " << dt_s);
  auto& motor = impl_->motors[joint];
  if (!motor) {
    motor = std::make_unique<btMultiBodyJointMotor>(impl_->multibody.get(), joint, 0.0, 0.0);
    impl_->world->addMultiBodyConstraint(motor.get());
  }
  motor->setPositionTarget(target_q, position_gain);
  motor->setVelocityTarget(target_qd, 1.0);
  motor->setMaxAppliedImpulse(max_effort * dt_s);
}

void UrdfMultibody::CoupleJoints(int a, int b, double max_effort, double dt_s) {
  SAIL_THROW_UNLESS(a >= 0 && a < num_joints() && b >= 0 && b < num_joints() && a != b,
                    "CoupleJoints: bad joints " << a << ", " << b);
  btMultiBody* mb = impl_->multibody.get();
  // The gear row is qd_a + ratio qd_b = 0: ratio -1 keeps the joints equal.
  auto gear = std::make_unique<btMultiBodyGearConstraint>(
      mb, a, mb, b, btVector3(0, 0, 0), btVector3(0, 0, 0), btMatrix3x3::getIdentity(),
      btMatrix3x3::getIdentity());
  gear->setGearRatio(-1.0);
  gear->setErp(0.2);
  gear->setMaxAppliedImpulse(max_effort * dt_s);
  impl_->world->addMultiBodyConstraint(gear.get());
  impl_->couplings.push_back(std::move(gear));
}

Eigen::Isometry3d UrdfMultibody::LinkPose(const std::string& link) const {
  auto it = impl_->links.find(link);
  SAIL_THROW_UNLESS(it != impl_->links.end(), "simulated robot has no link '" << link << "'");
  const Body& body = impl_->bodies[static_cast<size_t>(it->second.body)];
  const btTransform world_com = body.index < 0
                                    ? impl_->multibody->getBaseWorldTransform()
                                    : impl_->multibody->getLink(body.index).m_cachedWorldTransform;
  return ToEigen(world_com) * body.link_to_com.inverse() * it->second.from_root;
}

const Eigen::VectorXd& UrdfMultibody::joint_damping() const { return impl_->damping; }
const Eigen::VectorXd& UrdfMultibody::joint_friction() const { return impl_->friction; }

btMultiBody* UrdfMultibody::multibody() { return impl_->multibody.get(); }

btMultiBodyLinkCollider* UrdfMultibody::LinkCollider(const std::string& link) {
  auto it = impl_->links.find(link);
  SAIL_THROW_UNLESS(it != impl_->links.end(), "simulated robot has no link '" << link << "'");
  const int index = impl_->bodies[static_cast<size_t>(it->second.body)].index;
  return index < 0 ? impl_->multibody->getBaseCollider()
                   : impl_->multibody->getLink(index).m_collider;
}

}  // namespace sail::server
