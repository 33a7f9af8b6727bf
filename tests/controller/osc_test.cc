// The OSC's pieces against their definitions, on random configurations.
#include "sail/controller/osc.h"

#include <gtest/gtest.h>

#include <random>

#include "sail/common/check.h"

namespace sail::controller {
namespace {

const std::string kData = SAIL_TEST_DATA_DIR;

class OscTest : public ::testing::TestWithParam<std::string> {
 protected:
  void SetUp() override {
    description_ = robots::LoadRobotDescription(kData + "/robots/" + GetParam() + "/robot.yaml");
    model_ =
        std::make_unique<robots::RobotModel>(robots::RobotModel::FromDescription(description_));
  }
  Eigen::VectorXd Random(double spread) {
    Eigen::VectorXd q = description_.home_q_rad;
    for (int i = 0; i < q.size(); ++i)
      q[i] += std::uniform_real_distribution<double>(-spread, spread)(rng_);
    return q;
  }
  robots::RobotDescription description_;
  std::unique_ptr<robots::RobotModel> model_;
  std::mt19937 rng_{3};
};

TEST_P(OscTest, LambdaIsTheInverseOfTheTaskSpaceInverseInertia) {
  OscLimits exact;
  exact.singular_damping = 1e-9;
  OperationalSpaceController osc(*model_, HighGains(), exact, description_.home_q_rad);
  for (int k = 0; k < 20; ++k) {
    const Eigen::VectorXd q = Random(0.5);
    const robots::Jacobian j = model_->TipJacobian(q);
    const Matrix6d lambda_inv = j * model_->MassMatrix(q).ldlt().solve(j.transpose());
    EXPECT_LT((osc.Lambda(q) * lambda_inv - Matrix6d::Identity()).norm(), 1e-6) << q.transpose();
  }
}

TEST_P(OscTest, NullSpaceTorquesCauseNoTaskAcceleration) {
  OscLimits exact;
  exact.singular_damping = 1e-9;
  OperationalSpaceController osc(*model_, HighGains(), exact, description_.home_q_rad);
  for (int k = 0; k < 20; ++k) {
    const Eigen::VectorXd q = Random(0.5);
    const Eigen::MatrixXd n = osc.NullSpaceProjector(q);
    const robots::Jacobian j = model_->TipJacobian(q);
    const Eigen::MatrixXd m = model_->MassMatrix(q);
    const Eigen::VectorXd tau = Eigen::VectorXd::Random(model_->dof()) * 10.0;
    // Task acceleration from the projected torque: J M^-1 N tau = 0.
    EXPECT_LT((j * m.ldlt().solve(n * tau)).norm(), 1e-6);
    // Task forces pass through unchanged: N J^T F = 0 removes nothing of the task.
    const Vector6d f = Vector6d::Random();
    EXPECT_LT((n * j.transpose() * f).norm(), 1e-6);
    if (model_->dof() > 6) {
      EXPECT_GT(n.norm(), 0.5);  // a redundant arm keeps a null space
    }
  }
}

TEST_P(OscTest, DampedInverseStaysBoundedAtASingularity) {
  Matrix6d singular = Matrix6d::Identity();
  singular(5, 5) = 0.0;
  double min_eig = 1;
  const Matrix6d inv = DampedInverse(singular, 0.02, &min_eig);
  EXPECT_DOUBLE_EQ(min_eig, 0.0);
  EXPECT_TRUE(inv.allFinite());
  EXPECT_NEAR(inv(5, 5), 0.0, 1e-12);
  EXPECT_NEAR(inv(0, 0), 1.0, 1e-3);
}

TEST_P(OscTest, TorquesRespectEffortAndRateLimits) {
  OscLimits limits;
  limits.torque_rate_nm_s = 1000.0;
  OperationalSpaceController osc(*model_, SimHighGains(), limits, description_.home_q_rad);
  const Eigen::VectorXd q = description_.home_q_rad, qd = Eigen::VectorXd::Zero(model_->dof());
  OscTarget far;
  far.pose = model_->TipPose(q);
  far.pose.translation() += Eigen::Vector3d(2.0, -2.0, 2.0);  // absurdly far: saturates
  const double dt = 0.001;
  Eigen::VectorXd previous = osc.Compute(q, qd, far, dt);
  EXPECT_TRUE(osc.diagnostics().effort_limited);
  for (int k = 0; k < 50; ++k) {
    far.pose.translation() *= -1.0;  // flip the demand every tick
    const Eigen::VectorXd tau = osc.Compute(q, qd, far, dt);
    EXPECT_LE((tau.cwiseAbs() - model_->limits().effort_nm).maxCoeff(), 1e-9);
    EXPECT_LE((tau - previous).cwiseAbs().maxCoeff(), 1000.0 * dt + 1e-9);
    previous = tau;
  }
}

// A target farther than the speed bound's distance pulls like one at that
// distance, and a feed-forward twist beyond the robot's speed like one at it:
// a jumping reference moves the arm at its Cartesian limits.
TEST_P(OscTest, FarTargetsAndFastFeedForwardAreBoundedToTheRobotsSpeed) {
  const OscLimits limits;  // 1.7 m/s, 2.5 rad/s
  OperationalSpaceController osc(*model_, SimHighGains(), limits, description_.home_q_rad);
  const Eigen::VectorXd q = description_.home_q_rad, qd = Eigen::VectorXd::Zero(model_->dof());
  const Eigen::Isometry3d here = model_->TipPose(q);
  const OscGains g = SimHighGains();
  const double bound_m = limits.max_speed_m_s * g.kv_pos.x() / g.kp_pos.x();  // 5.7 cm
  const Eigen::Vector3d dir = Eigen::Vector3d(1, -2, 0.5).normalized();
  auto tau_at = [&](double distance_m, const Vector6d& twist) {
    OscTarget t;
    t.pose = here;
    t.pose.translation() += distance_m * dir;
    t.twist = twist;
    return osc.Compute(q, qd, t, 0.001);
  };
  const Vector6d still = Vector6d::Zero();
  const Eigen::VectorXd at_bound = tau_at(bound_m, still);
  EXPECT_LT((tau_at(0.3, still) - at_bound).norm(), 1e-9);
  EXPECT_TRUE(osc.diagnostics().speed_limited);
  EXPECT_NEAR(osc.diagnostics().error.head<3>().norm(), 0.3, 1e-9) << "diagnostics: raw error";
  // Within the bound the law is the plain one: half the distance, other torques.
  EXPECT_GT((tau_at(0.5 * bound_m, still) - at_bound).norm(), 1.0);
  EXPECT_FALSE(osc.diagnostics().speed_limited);
  // Feed-forward: 10 m/s along dir pulls like 1.7 m/s.
  Vector6d fast = Vector6d::Zero(), capped = Vector6d::Zero();
  fast.head<3>() = 10.0 * dir;
  capped.head<3>() = limits.max_speed_m_s * dir;
  EXPECT_LT((tau_at(0.0, fast) - tau_at(0.0, capped)).norm(), 1e-9);
  // Orientation: a half turn pulls like the rotation bound's angle.
  OscTarget turned;
  turned.pose = here;
  turned.pose.linear() = here.linear() * Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ());
  OscTarget bounded = turned;
  const double bound_rad = limits.max_angular_speed_rad_s * g.kv_rot.x() / g.kp_rot.x();
  bounded.pose.linear() = here.linear() * Eigen::AngleAxisd(bound_rad, Eigen::Vector3d::UnitZ());
  EXPECT_LT((osc.Compute(q, qd, turned, 0.001) - osc.Compute(q, qd, bounded, 0.001)).norm(), 1e-6);
}

TEST_P(OscTest, AtTheTargetAndAtRestOnlyGravityRemains) {
  OperationalSpaceController osc(*model_, HighGains(), OscLimits{}, description_.home_q_rad);
  const Eigen::VectorXd q = description_.home_q_rad, qd = Eigen::VectorXd::Zero(model_->dof());
  OscTarget here;
  here.pose = model_->TipPose(q);
  EXPECT_LT((osc.Compute(q, qd, here, 0.001) - model_->GravityTorques(q)).norm(), 1e-9);
}

TEST_P(OscTest, BadInputsAreRejected) {
  OperationalSpaceController osc(*model_, HighGains(), OscLimits{}, description_.home_q_rad);
  OscTarget t;
  EXPECT_THROW(osc.Compute(Eigen::VectorXd::Zero(2), Eigen::VectorXd::Zero(2), t, 0.001), Error);
  Eigen::VectorXd q = description_.home_q_rad;
  q[0] = std::nan("");
  EXPECT_THROW(osc.Compute(q, Eigen::VectorXd::Zero(q.size()), t, 0.001), Error);
  EXPECT_THROW(
      OperationalSpaceController(*model_, HighGains(), OscLimits{}, Eigen::VectorXd::Zero(1)),
      Error);
}

INSTANTIATE_TEST_SUITE_P(Robots, OscTest, ::testing::Values("franka_panda", "ur5e"));

TEST(OrientationError, SignAndMagnitude) {
  const Eigen::Matrix3d current =
      Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitX()).toRotationMatrix();
  const Eigen::Matrix3d target =
      Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()).toRotationMatrix() * current;
  const Eigen::Vector3d e = OrientationError(target, current);
  EXPECT_NEAR(e.x(), 0.0, 1e-12);
  EXPECT_NEAR(e.y(), 0.0, 1e-12);
  EXPECT_NEAR(e.z(), 0.3, 1e-12);  // rotate +0.3 rad about z to reach the target
  EXPECT_NEAR(OrientationError(current, target).z(), -0.3, 1e-12);
  EXPECT_LT(OrientationError(current, current).norm(), 1e-12);
}

TEST(Gains, CriticalDampingFromStiffness) {
  const OscGains g = OscGains::FromStiffness(300, 400, 1.0);
  EXPECT_NEAR(g.kv_pos.x(), 34.64, 0.01);  // the paper's 34.6
  EXPECT_NEAR(g.kv_rot.x(), 40.0, 1e-9);
  EXPECT_NEAR(TeleopGains().kv_pos.x(), 24.49, 0.01);  // the paper's 24.5
  EXPECT_NEAR(TeleopGains().kv_rot.x(), 31.62, 0.01);  // the paper's 31.6
}

TEST(Gains, ByNameIncludingAStiffnessWithADampingRatio) {
  EXPECT_NEAR(GainsByName("1000").kv_pos.x(), 2 * std::sqrt(1000.0), 1e-9);
  // The paper's Lift: Kp 3000, damping ratio 0.5, on position and rotation.
  const OscGains lift = GainsByName("3000:0.5");
  EXPECT_DOUBLE_EQ(lift.kp_pos.x(), 3000);
  EXPECT_DOUBLE_EQ(lift.kp_rot.z(), 3000);
  EXPECT_NEAR(lift.kv_pos.y(), std::sqrt(3000.0), 1e-9);
  EXPECT_EQ(GainsByName("teleop").kp_pos, TeleopGains().kp_pos);
  for (const char* bad :
       {"", "fast", "-5", "3000:", ":0.5", "3000:0", "3000:x", "3000:0.5:1", "nan", "3000:inf"})
    EXPECT_THROW(GainsByName(bad), Error) << "'" << bad << "'";
}

TEST(Gains, ASettingIsParsedOnceAndKeepsItsName) {
  const GainsSetting lift = GainsSetting::Parse("3000:0.5");
  EXPECT_EQ(lift.preset, GainsSetting::Preset::kStiffness);
  EXPECT_DOUBLE_EQ(lift.kp, 3000);
  EXPECT_DOUBLE_EQ(lift.damping_ratio, 0.5);
  EXPECT_EQ(lift.name, "3000:0.5");
  EXPECT_EQ(GainsSetting::Parse("1000"), GainsSetting::Parse("1000:1.0")) << "the same gains";
  EXPECT_NE(GainsSetting::Parse("1000"), GainsSetting::Parse("1000:0.5"));
  EXPECT_EQ(GainsSetting{}.preset, GainsSetting::Preset::kTeleop);
  EXPECT_EQ(GainsSetting{}.Gains().kp_pos, TeleopGains().kp_pos);
  EXPECT_EQ(GainsSetting::Parse("sim").Gains().kv_rot, SimHighGains().kv_rot);
  EXPECT_EQ(GainsSetting::Parse("high").Gains().kp_rot, HighGains().kp_rot);
}

}  // namespace
}  // namespace sail::controller
