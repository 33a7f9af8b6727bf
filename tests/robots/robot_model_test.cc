// Validates the robot models against computations that do not share code
// with them: DH chains written from the manufacturers' tables, finite
// differences of forward kinematics, kinetic and potential energy summed
// link by link from the URDF's inertials.
#include "sail/robots/robot_model.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include <Eigen/Eigenvalues>

#include "sail/common/check.h"
#include "sail/robots/urdf.h"

namespace sail::robots {
namespace {

using Eigen::Isometry3d;
using Eigen::Matrix3d;
using Eigen::Vector3d;
using Eigen::VectorXd;

const std::string kData = SAIL_TEST_DATA_DIR;

Isometry3d Rx(double t) { return Isometry3d(Eigen::AngleAxisd(t, Vector3d::UnitX())); }
Isometry3d Rz(double t) { return Isometry3d(Eigen::AngleAxisd(t, Vector3d::UnitZ())); }
Isometry3d Tx(double d) { return Isometry3d(Eigen::Translation3d(d, 0, 0)); }
Isometry3d Tz(double d) { return Isometry3d(Eigen::Translation3d(0, 0, d)); }

// Franka's published modified-DH table: frame i = frame i-1 * Rx(alpha) Tx(a) Tz(d) Rz(q).
std::vector<Isometry3d> PandaDhFrames(const VectorXd& q) {
  const double pi = M_PI;
  const double a[8] = {0, 0, 0, 0.0825, -0.0825, 0, 0.088, 0};
  const double alpha[8] = {0, -pi / 2, pi / 2, pi / 2, -pi / 2, pi / 2, pi / 2, 0};
  const double d[8] = {0.333, 0, 0.316, 0, 0.384, 0, 0, 0.107};
  std::vector<Isometry3d> frames;
  Isometry3d t = Isometry3d::Identity();
  for (int i = 0; i < 8; ++i) {
    t = t * Rx(alpha[i]) * Tx(a[i]) * Tz(d[i]) * Rz(i < 7 ? q[i] : 0.0);
    frames.push_back(t);
  }
  // Franka Hand: rotated -45 deg about the flange axis, TCP 103.4 mm out.
  frames.push_back(frames.back() * Rz(-pi / 4) * Tz(0.1034));
  return frames;
}

// UR's published standard-DH table: frame i = frame i-1 * Rz(q) Tz(d) Tx(a) Rx(alpha).
std::vector<Isometry3d> Ur5eDhFrames(const VectorXd& q) {
  const double pi = M_PI;
  const double a[6] = {0, -0.425, -0.3922, 0, 0, 0};
  const double alpha[6] = {pi / 2, 0, 0, pi / 2, -pi / 2, 0};
  const double d[6] = {0.1625, 0, 0, 0.1333, 0.0997, 0.0996};
  std::vector<Isometry3d> frames;
  Isometry3d t = Isometry3d::Identity();
  for (int i = 0; i < 6; ++i) {
    t = t * Rz(q[i]) * Tz(d[i]) * Tx(a[i]) * Rx(alpha[i]);
    frames.push_back(t);
  }
  frames.push_back(frames.back() * Tz(0.145));  // gripper TCP
  return frames;
}

VectorXd RandomConfiguration(const RobotModel& m, std::mt19937* rng) {
  VectorXd q(m.dof());
  for (int i = 0; i < m.dof(); ++i) {
    const double lo = std::max(m.limits().lower_rad[i], -M_PI),
                 hi = std::min(m.limits().upper_rad[i], M_PI);
    q[i] = std::uniform_real_distribution<double>(lo, hi)(*rng);
  }
  return q;
}

VectorXd RandomVelocity(int n, std::mt19937* rng) {
  VectorXd qd(n);
  for (int i = 0; i < n; ++i) qd[i] = std::uniform_real_distribution<double>(-1.5, 1.5)(*rng);
  return qd;
}

double PoseError(const Isometry3d& a, const Isometry3d& b) {
  const double angle = Eigen::AngleAxisd(a.linear().transpose() * b.linear()).angle();
  return (a.translation() - b.translation()).norm() + angle;
}

// Angular velocity w such that R1 = exp([w] h) R0.
Vector3d RotationRate(const Matrix3d& r0, const Matrix3d& r1, double h) {
  const Eigen::AngleAxisd aa(r1 * r0.transpose());
  return aa.axis() * aa.angle() / h;
}

class ModelTest : public ::testing::TestWithParam<std::string> {
 protected:
  void SetUp() override {
    description_ = LoadRobotDescription(kData + "/robots/" + GetParam() + "/robot.yaml");
    urdf_ = LoadUrdf(description_.urdf_path);
    model_ = std::make_unique<RobotModel>(urdf_, description_.base_link, description_.ee_link);
  }

  // Kinetic energy summed over the URDF's links from finite-difference link
  // velocities (fingers at zero, as the model lumps them).
  double KineticEnergy(const VectorXd& q, const VectorXd& qd) const {
    const double h = 1e-6;
    double energy = 0;
    for (const auto& name : model_->link_names()) {
      const auto link = urdf_.model->getLink(name);
      if (!link->inertial) continue;
      const auto& in = *link->inertial;
      const Isometry3d c = Isometry3d(Eigen::Translation3d(
                               in.origin.position.x, in.origin.position.y, in.origin.position.z)) *
                           Eigen::Quaterniond(in.origin.rotation.w, in.origin.rotation.x,
                                              in.origin.rotation.y, in.origin.rotation.z);
      const Isometry3d p0 = model_->LinkPose(q - h * qd, name) * c;
      const Isometry3d p1 = model_->LinkPose(q + h * qd, name) * c;
      const Vector3d v = (p1.translation() - p0.translation()) / (2 * h);
      const Vector3d w = RotationRate(p0.linear(), p1.linear(), 2 * h);
      Matrix3d inertia;
      inertia << in.ixx, in.ixy, in.ixz, in.ixy, in.iyy, in.iyz, in.ixz, in.iyz, in.izz;
      const Matrix3d world_inertia = p1.linear() * inertia * p1.linear().transpose();
      energy += 0.5 * in.mass * v.squaredNorm() + 0.5 * w.dot(world_inertia * w);
    }
    return energy;
  }

  double PotentialEnergy(const VectorXd& q) const {
    double energy = 0;
    for (const auto& name : model_->link_names()) {
      const auto link = urdf_.model->getLink(name);
      if (!link->inertial) continue;
      const auto& o = link->inertial->origin.position;
      const Vector3d com = model_->LinkPose(q, name) * Vector3d(o.x, o.y, o.z);
      energy -= link->inertial->mass * model_->gravity().dot(com);
    }
    return energy;
  }

  RobotDescription description_;
  Urdf urdf_;
  std::unique_ptr<RobotModel> model_;
  std::mt19937 rng_{42};
};

TEST_P(ModelTest, ForwardKinematicsMatchesPublishedDhChain) {
  const bool panda = GetParam() == "franka_panda";
  const std::vector<std::string> links =
      panda ? std::vector<std::string>{"panda_link1", "panda_link2", "panda_link3",
                                       "panda_link4", "panda_link5", "panda_link6",
                                       "panda_link7", "panda_link8", "panda_hand_tcp"}
            : std::vector<std::string>{"", "", "", "", "", "flange", "gripper_tcp"};
  std::vector<VectorXd> configurations = {description_.home_q_rad, VectorXd::Zero(model_->dof())};
  for (int k = 0; k < 50; ++k) configurations.push_back(RandomConfiguration(*model_, &rng_));
  for (const VectorXd& q : configurations) {
    const auto dh = panda ? PandaDhFrames(q) : Ur5eDhFrames(q);
    for (size_t i = 0; i < links.size(); ++i) {
      if (links[i].empty()) continue;
      EXPECT_LT(PoseError(model_->LinkPose(q, links[i]), dh[i]), 1e-9)
          << links[i] << " at q = " << q.transpose();
    }
    EXPECT_LT(PoseError(model_->TipPose(q), dh.back()), 1e-9);
  }
}

TEST(ModelHome, PandaReadyPoseToolPosition) {
  // At Franka's ready pose the hand points straight down, its TCP 0.307 m in
  // front of the base and 0.1034 m below the flange (0.590 m up).
  const auto d = LoadRobotDescription(kData + "/robots/franka_panda/robot.yaml");
  const RobotModel model = RobotModel::FromDescription(d);
  const Isometry3d tcp = model.TipPose(d.home_q_rad);
  EXPECT_NEAR(tcp.translation().x(), 0.3069, 1e-3);
  EXPECT_NEAR(tcp.translation().y(), 0.0, 1e-6);
  EXPECT_NEAR(tcp.translation().z(), 0.5903 - 0.1034, 1e-3);
  EXPECT_NEAR(tcp.linear()(2, 2), -1.0, 1e-6);
}

TEST_P(ModelTest, JacobianMatchesFiniteDifferences) {
  const double h = 1e-6;
  for (int k = 0; k < 20; ++k) {
    const VectorXd q = RandomConfiguration(*model_, &rng_);
    for (const auto& link : model_->link_names()) {
      const Jacobian j = model_->LinkJacobian(q, link);
      for (int c = 0; c < model_->dof(); ++c) {
        const VectorXd dq = VectorXd::Unit(model_->dof(), c) * h;
        const Isometry3d p0 = model_->LinkPose(q - dq, link), p1 = model_->LinkPose(q + dq, link);
        const Vector3d v = (p1.translation() - p0.translation()) / (2 * h);
        const Vector3d w = RotationRate(p0.linear(), p1.linear(), 2 * h);
        EXPECT_LT((j.col(c).head<3>() - v).norm(), 1e-6) << link << " column " << c;
        EXPECT_LT((j.col(c).tail<3>() - w).norm(), 1e-6) << link << " column " << c;
      }
    }
  }
}

TEST_P(ModelTest, TipPoseAndTwistInOnePassMatchPoseAndJacobian) {
  std::uniform_real_distribution<double> speed(-1.5, 1.5);
  for (int k = 0; k < 20; ++k) {
    const VectorXd q = RandomConfiguration(*model_, &rng_);
    VectorXd qd(model_->dof());
    for (int i = 0; i < qd.size(); ++i) qd[i] = speed(rng_);
    const RobotModel::PoseTwist tip = model_->TipPoseAndTwist(q, qd);
    // The pose is the recursive solver's, to the bit; the twist is J qd.
    EXPECT_TRUE(tip.pose.matrix() == model_->TipPose(q).matrix()) << "sample " << k;
    const Eigen::Matrix<double, 6, 1> expected = model_->TipJacobian(q) * qd;
    EXPECT_LT((tip.twist - expected).norm(), 1e-12) << "sample " << k;
  }
  EXPECT_THROW(model_->TipPoseAndTwist(description_.home_q_rad, VectorXd::Zero(model_->dof() + 1)),
               Error);
  VectorXd qd = VectorXd::Zero(model_->dof());
  qd[0] = std::nan("");
  EXPECT_THROW(model_->TipPoseAndTwist(description_.home_q_rad, qd), Error);
}

TEST_P(ModelTest, MassMatrixIsSymmetricPositiveDefiniteAndGivesKineticEnergy) {
  for (int k = 0; k < 20; ++k) {
    const VectorXd q = RandomConfiguration(*model_, &rng_);
    const VectorXd qd = RandomVelocity(model_->dof(), &rng_);
    const Eigen::MatrixXd m = model_->MassMatrix(q);
    EXPECT_LT((m - m.transpose()).norm(), 1e-12);
    EXPECT_GT(Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(m).eigenvalues().minCoeff(), 0.0);
    const double model_energy = 0.5 * qd.dot(m * qd);
    EXPECT_NEAR(model_energy, KineticEnergy(q, qd), 1e-6 * std::max(1.0, model_energy))
        << q.transpose();
  }
}

TEST_P(ModelTest, GravityTorquesAreThePotentialEnergyGradient) {
  const double h = 1e-6;
  for (int k = 0; k < 20; ++k) {
    const VectorXd q = RandomConfiguration(*model_, &rng_);
    const VectorXd g = model_->GravityTorques(q);
    for (int c = 0; c < model_->dof(); ++c) {
      const VectorXd dq = VectorXd::Unit(model_->dof(), c) * h;
      const double dv = (PotentialEnergy(q + dq) - PotentialEnergy(q - dq)) / (2 * h);
      EXPECT_NEAR(g[c], dv, 1e-5) << "joint " << c << " at " << q.transpose();
    }
  }
}

TEST_P(ModelTest, CoriolisTorquesFollowLagrangesEquation) {
  // With qdd = 0: C(q, qd) qd = dM/dt qd - dT/dq, T = qd' M(q) qd / 2.
  const double h = 1e-6;
  for (int k = 0; k < 10; ++k) {
    const VectorXd q = RandomConfiguration(*model_, &rng_);
    const VectorXd qd = RandomVelocity(model_->dof(), &rng_);
    const Eigen::MatrixXd m_dot =
        (model_->MassMatrix(q + h * qd) - model_->MassMatrix(q - h * qd)) / (2 * h);
    VectorXd expected = m_dot * qd;
    for (int c = 0; c < model_->dof(); ++c) {
      const VectorXd dq = VectorXd::Unit(model_->dof(), c) * h;
      const double t1 = 0.5 * qd.dot(model_->MassMatrix(q + dq) * qd);
      const double t0 = 0.5 * qd.dot(model_->MassMatrix(q - dq) * qd);
      expected[c] -= (t1 - t0) / (2 * h);
    }
    EXPECT_LT((model_->CoriolisTorques(q, qd) - expected).norm(), 1e-5) << q.transpose();
  }
}

TEST_P(ModelTest, LimitsComeFromTheUrdf) {
  const JointLimits& l = model_->limits();
  for (int i = 0; i < model_->dof(); ++i) {
    const auto j = urdf_.model->getJoint(model_->joint_names()[i]);
    EXPECT_EQ(l.lower_rad[i], j->limits->lower);
    EXPECT_EQ(l.upper_rad[i], j->limits->upper);
    EXPECT_EQ(l.velocity_rad_s[i], j->limits->velocity);
    EXPECT_EQ(l.effort_nm[i], j->limits->effort);
  }
}

TEST_P(ModelTest, RejectsBadArguments) {
  EXPECT_THROW(model_->TipPose(VectorXd::Zero(model_->dof() + 1)), Error);
  VectorXd q = description_.home_q_rad;
  q[1] = std::nan("");
  EXPECT_THROW(model_->GravityTorques(q), Error);
  try {
    model_->LinkPose(description_.home_q_rad, "no_such_link");
    FAIL() << "no throw";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("no link 'no_such_link'"), std::string::npos) << e.what();
  }
  EXPECT_THROW(RobotModel(urdf_, description_.base_link, "nowhere"), Error);
  EXPECT_THROW(RobotModel(urdf_, description_.ee_link, description_.base_link), Error);
}

INSTANTIATE_TEST_SUITE_P(Robots, ModelTest, ::testing::Values("franka_panda", "ur5e"));

}  // namespace
}  // namespace sail::robots
