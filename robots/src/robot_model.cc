#include "sail/robots/robot_model.h"

#include <kdl/chaindynparam.hpp>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainjnttojacsolver.hpp>
#include <kdl/tree.hpp>

#include <map>
#include <sstream>

#include "sail/common/check.h"

namespace sail::robots {
namespace {

KDL::Frame ToKdl(const urdf::Pose& p) {
  return KDL::Frame(
      KDL::Rotation::Quaternion(p.rotation.x, p.rotation.y, p.rotation.z, p.rotation.w),
      KDL::Vector(p.position.x, p.position.y, p.position.z));
}

Eigen::Isometry3d ToEigen(const KDL::Frame& f) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  for (int r = 0; r < 3; ++r) {
    t.translation()[r] = f.p[r];
    for (int c = 0; c < 3; ++c) t.linear()(r, c) = f.M(r, c);
  }
  return t;
}

KDL::Joint ToKdlJoint(const urdf::Joint& j, const KDL::Frame& origin) {
  KDL::Vector axis = origin.M * KDL::Vector(j.axis.x, j.axis.y, j.axis.z);
  axis.Normalize();
  switch (j.type) {
    case urdf::Joint::REVOLUTE:
    case urdf::Joint::CONTINUOUS:
      return KDL::Joint(j.name, origin.p, axis, KDL::Joint::RotAxis);
    case urdf::Joint::PRISMATIC:
      return KDL::Joint(j.name, origin.p, axis, KDL::Joint::TransAxis);
    default:
      return KDL::Joint(j.name, KDL::Joint::None);
  }
}

KDL::RigidBodyInertia ToKdlInertia(const urdf::Link& link) {
  if (!link.inertial) return KDL::RigidBodyInertia::Zero();
  const urdf::Inertial& in = *link.inertial;
  // urdf gives the inertia about the CoM in the inertial frame; KDL wants it
  // in the link frame.
  const KDL::RotationalInertia about_com(in.ixx, in.iyy, in.izz, in.ixy, in.ixz, in.iyz);
  return ToKdl(in.origin) * KDL::RigidBodyInertia(in.mass, KDL::Vector::Zero(), about_com);
}

// Adds `link`'s subtree below `parent` in the KDL tree, and records the
// names of the links in depth-first order.
void AddSubtree(const urdf::Link& link, KDL::Tree* tree, std::vector<std::string>* order) {
  for (const auto& child : link.child_links) {
    const urdf::Joint& j = *child->parent_joint;
    const KDL::Frame origin = ToKdl(j.parent_to_joint_origin_transform);
    tree->addSegment(KDL::Segment(child->name, ToKdlJoint(j, origin), origin, ToKdlInertia(*child)),
                     link.name);
    order->push_back(child->name);
    AddSubtree(*child, tree, order);
  }
}

// Inertia of the subtree rooted at `element`, in its parent's frame, with all
// of the subtree's joints at zero.
KDL::RigidBodyInertia SubtreeInertia(const KDL::SegmentMap::const_iterator& element) {
  const KDL::Segment& segment = GetTreeElementSegment(element->second);
  KDL::RigidBodyInertia sum = segment.getInertia();
  for (const auto& child : GetTreeElementChildren(element->second))
    sum = sum + SubtreeInertia(child);
  return segment.pose(0.0) * sum;
}

bool IsMovable(const KDL::Segment& s) { return s.getJoint().getType() != KDL::Joint::None; }

}  // namespace

// Kinematics of one link: the chain base -> link and where its movable
// joints sit in the model's q.
struct LinkChain {
  KDL::Chain chain;
  std::vector<int> dof_index;  // per movable joint of `chain`; -1 = off-arm, held at zero
  std::unique_ptr<KDL::ChainFkSolverPos_recursive> fk;
  std::unique_ptr<KDL::ChainJntToJacSolver> jac;
  mutable KDL::JntArray q;
  mutable KDL::Jacobian jacobian;
};

struct RobotModel::Impl {
  std::string name, base, tip;
  std::vector<std::string> joint_names, link_names;
  JointLimits limits;
  Eigen::Vector3d gravity{0.0, 0.0, -kStandardGravity_m_s2};
  KDL::Chain dynamics_chain;  // base -> tip with off-chain subtrees lumped
  std::unique_ptr<KDL::ChainDynParam> dynamics;
  std::map<std::string, LinkChain> links;
  mutable KDL::JntArray q, qd, torques;
  mutable KDL::JntSpaceInertiaMatrix mass;

  const LinkChain& Link(const std::string& link) const {
    auto it = links.find(link);
    if (it == links.end()) {
      std::ostringstream known;
      for (const auto& l : link_names) known << " " << l;
      SAIL_THROW("robot '" << name << "' has no link '" << link << "' below base '" << base
                           << "'; links:" << known.str());
    }
    return it->second;
  }

  void CheckQ(const Eigen::VectorXd& v, const char* what) const {
    SAIL_THROW_UNLESS(v.size() == static_cast<Eigen::Index>(joint_names.size()),
                      "robot '" << name << "': " << what << " has " << v.size()
                                << " values, expected " << joint_names.size());
    SAIL_THROW_UNLESS(v.allFinite(), "robot '" << name << "': " << what << " is not finite");
  }

  void LoadQ(const Eigen::VectorXd& v, const LinkChain& lc) const {
    for (size_t i = 0; i < lc.dof_index.size(); ++i)
      lc.q(static_cast<unsigned>(i)) = lc.dof_index[i] >= 0 ? v[lc.dof_index[i]] : 0.0;
  }

  void RebuildDynamics() {
    dynamics = std::make_unique<KDL::ChainDynParam>(
        dynamics_chain, KDL::Vector(gravity.x(), gravity.y(), gravity.z()));
  }
};

RobotModel::RobotModel(const Urdf& urdf, const std::string& base_link, const std::string& tip_link)
    : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.name = urdf.model->getName();
  m.base = base_link;
  m.tip = tip_link;
  const auto base = urdf.model->getLink(base_link);
  SAIL_THROW_UNLESS(base != nullptr, "robot description '" << urdf.path << "' has no link '"
                                                           << base_link << "' (base link)");
  SAIL_THROW_UNLESS(urdf.model->getLink(tip_link) != nullptr, "robot description '"
                                                                  << urdf.path << "' has no link '"
                                                                  << tip_link << "' (tip link)");

  // The KDL tree of everything below the base.
  KDL::Tree tree(base_link);
  m.link_names.push_back(base_link);
  AddSubtree(*base, &tree, &m.link_names);
  SAIL_THROW_UNLESS(tree.getSegment(tip_link) != tree.getSegments().end(),
                    "robot description '" << urdf.path << "': tip link '" << tip_link
                                          << "' is not below base link '" << base_link << "'");

  // Arm degrees of freedom: the movable joints on base -> tip.
  KDL::Chain arm;
  tree.getChain(base_link, tip_link, arm);
  for (const auto& s : arm.segments) {
    if (!IsMovable(s)) continue;
    m.joint_names.push_back(s.getJoint().getName());
  }
  const auto n = static_cast<Eigen::Index>(m.joint_names.size());
  SAIL_THROW_UNLESS(n > 0, "robot description '" << urdf.path << "': no movable joint between '"
                                                 << base_link << "' and '" << tip_link << "'");
  m.limits.lower_rad.resize(n);
  m.limits.upper_rad.resize(n);
  m.limits.velocity_rad_s.resize(n);
  m.limits.effort_nm.resize(n);
  std::map<std::string, int> dof_of;
  for (Eigen::Index i = 0; i < n; ++i) {
    const auto& j = urdf.model->getJoint(m.joint_names[i]);
    const bool continuous = j->type == urdf::Joint::CONTINUOUS;
    m.limits.lower_rad[i] = continuous ? -1e300 : j->limits->lower;
    m.limits.upper_rad[i] = continuous ? 1e300 : j->limits->upper;
    m.limits.velocity_rad_s[i] = j->limits->velocity;
    m.limits.effort_nm[i] = j->limits->effort;
    dof_of[m.joint_names[i]] = static_cast<int>(i);
  }

  // Dynamics chain: each arm segment carries the lumped subtrees hanging off it.
  for (const auto& s : arm.segments) {
    const auto element = tree.getSegment(s.getName());
    KDL::RigidBodyInertia inertia = s.getInertia();
    for (const auto& child : GetTreeElementChildren(element->second)) {
      bool on_arm = false;
      for (const auto& a : arm.segments) on_arm = on_arm || a.getName() == child->first;
      if (!on_arm) inertia = inertia + SubtreeInertia(child);
    }
    m.dynamics_chain.addSegment(
        KDL::Segment(s.getName(), s.getJoint(), s.getFrameToTip(), inertia));
  }
  m.RebuildDynamics();

  // Kinematics of every link below the base.
  for (const auto& link : m.link_names) {
    // KDL solvers keep a reference to their chain: build them in place.
    LinkChain& lc = m.links[link];
    tree.getChain(base_link, link, lc.chain);
    for (const auto& s : lc.chain.segments) {
      if (!IsMovable(s)) continue;
      auto it = dof_of.find(s.getJoint().getName());
      lc.dof_index.push_back(it == dof_of.end() ? -1 : it->second);
    }
    lc.fk = std::make_unique<KDL::ChainFkSolverPos_recursive>(lc.chain);
    lc.jac = std::make_unique<KDL::ChainJntToJacSolver>(lc.chain);
    lc.q = KDL::JntArray(lc.chain.getNrOfJoints());
    lc.jacobian = KDL::Jacobian(lc.chain.getNrOfJoints());
  }
  m.q = KDL::JntArray(static_cast<unsigned>(n));
  m.qd = KDL::JntArray(static_cast<unsigned>(n));
  m.torques = KDL::JntArray(static_cast<unsigned>(n));
  m.mass = KDL::JntSpaceInertiaMatrix(static_cast<unsigned>(n));
}

RobotModel RobotModel::FromDescription(const RobotDescription& d) {
  RobotModel model(LoadUrdf(d.urdf_path), d.base_link, d.ee_link);
  SAIL_THROW_UNLESS(d.home_q_rad.size() == model.dof(),
                    "robot '" << d.name << "': home_q_rad has " << d.home_q_rad.size()
                              << " values but the arm has " << model.dof() << " joints");
  return model;
}

RobotModel::RobotModel(RobotModel&&) noexcept = default;
RobotModel& RobotModel::operator=(RobotModel&&) noexcept = default;
RobotModel::~RobotModel() = default;

const std::string& RobotModel::name() const { return impl_->name; }
const std::string& RobotModel::base_link() const { return impl_->base; }
const std::string& RobotModel::tip_link() const { return impl_->tip; }
int RobotModel::dof() const { return static_cast<int>(impl_->joint_names.size()); }
const std::vector<std::string>& RobotModel::joint_names() const { return impl_->joint_names; }
const JointLimits& RobotModel::limits() const { return impl_->limits; }
const std::vector<std::string>& RobotModel::link_names() const { return impl_->link_names; }
bool RobotModel::HasLink(const std::string& link) const { return impl_->links.count(link) > 0; }

void RobotModel::SetGravity(const Eigen::Vector3d& gravity_m_s2) {
  SAIL_THROW_UNLESS(gravity_m_s2.allFinite(), "gravity must be finite");
  impl_->gravity = gravity_m_s2;
  impl_->RebuildDynamics();
}
const Eigen::Vector3d& RobotModel::gravity() const { return impl_->gravity; }

Eigen::Isometry3d RobotModel::LinkPose(const Eigen::VectorXd& q, const std::string& link) const {
  impl_->CheckQ(q, "q");
  const LinkChain& lc = impl_->Link(link);
  impl_->LoadQ(q, lc);
  KDL::Frame f;
  lc.fk->JntToCart(lc.q, f);
  return ToEigen(f);
}

Eigen::Isometry3d RobotModel::TipPose(const Eigen::VectorXd& q) const {
  return LinkPose(q, impl_->tip);
}

Jacobian RobotModel::LinkJacobian(const Eigen::VectorXd& q, const std::string& link) const {
  impl_->CheckQ(q, "q");
  const LinkChain& lc = impl_->Link(link);
  impl_->LoadQ(q, lc);
  Jacobian j = Jacobian::Zero(6, dof());
  if (lc.chain.getNrOfJoints() == 0) return j;
  lc.jac->JntToJac(lc.q, lc.jacobian);
  for (size_t i = 0; i < lc.dof_index.size(); ++i)
    if (lc.dof_index[i] >= 0)
      j.col(lc.dof_index[i]) = lc.jacobian.data.col(static_cast<Eigen::Index>(i));
  return j;
}

Jacobian RobotModel::TipJacobian(const Eigen::VectorXd& q) const {
  return LinkJacobian(q, impl_->tip);
}

RobotModel::PoseTwist RobotModel::TipPoseAndTwist(const Eigen::VectorXd& q,
                                                  const Eigen::VectorXd& qd) const {
  impl_->CheckQ(q, "q");
  impl_->CheckQ(qd, "qd");
  const LinkChain& lc = impl_->Link(impl_->tip);
  // Walk the chain as the recursive FK solver does (so the pose is the same
  // to the bit), carrying the twist of the current frame's origin.
  KDL::Frame t = KDL::Frame::Identity();
  KDL::Twist v = KDL::Twist::Zero();
  size_t j = 0;
  for (const KDL::Segment& s : lc.chain.segments) {
    double qj = 0.0, qdj = 0.0;
    if (IsMovable(s)) {
      const int d = lc.dof_index[j++];
      if (d >= 0) {
        qj = q[d];
        qdj = qd[d];
      }
    }
    const KDL::Frame step = s.pose(qj);
    // The accumulated twist seen at the segment's tip, plus the segment's
    // own joint motion (expressed in its base frame, at its tip), in base.
    v = v.RefPoint(t.M * step.p);
    if (qdj != 0.0) v += t.M * s.twist(qj, qdj);
    t = t * step;
  }
  PoseTwist out;
  out.pose = ToEigen(t);
  out.twist << v.vel.x(), v.vel.y(), v.vel.z(), v.rot.x(), v.rot.y(), v.rot.z();
  return out;
}

Eigen::MatrixXd RobotModel::MassMatrix(const Eigen::VectorXd& q) const {
  impl_->CheckQ(q, "q");
  impl_->q.data = q;
  impl_->dynamics->JntToMass(impl_->q, impl_->mass);
  return impl_->mass.data;
}

Eigen::VectorXd RobotModel::GravityTorques(const Eigen::VectorXd& q) const {
  impl_->CheckQ(q, "q");
  impl_->q.data = q;
  impl_->dynamics->JntToGravity(impl_->q, impl_->torques);
  return impl_->torques.data;
}

Eigen::VectorXd RobotModel::CoriolisTorques(const Eigen::VectorXd& q,
                                            const Eigen::VectorXd& qd) const {
  impl_->CheckQ(q, "q");
  impl_->CheckQ(qd, "qd");
  impl_->q.data = q;
  impl_->qd.data = qd;
  impl_->dynamics->JntToCoriolis(impl_->q, impl_->qd, impl_->torques);
  return impl_->torques.data;
}

}  // namespace sail::robots
