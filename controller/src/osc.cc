#include "sail/controller/osc.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "sail/common/check.h"

namespace sail::controller {
namespace {

// v shortened to at most `max_norm` along its direction.
Eigen::Vector3d ClampNorm(const Eigen::Vector3d& v, double max_norm) {
  const double n = v.norm();
  return n > max_norm ? Eigen::Vector3d(v * (max_norm / n)) : v;
}

// The error at which Kp e = Kv v_max on the stiffest axis: the damped law
// then settles at v_max (infinite when there is no stiffness).
double MaxError(const Eigen::Vector3d& kp, const Eigen::Vector3d& kv, double v_max) {
  double ratio = std::numeric_limits<double>::infinity();
  for (int i = 0; i < 3; ++i)
    if (kp[i] > 0) ratio = std::min(ratio, kv[i] / kp[i]);
  return v_max * ratio;
}

}  // namespace

OscGains OscGains::FromStiffness(double kp_pos, double kp_rot, double damping_ratio) {
  SAIL_THROW_UNLESS(kp_pos >= 0 && kp_rot >= 0 && damping_ratio >= 0,
                    "OSC gains must be non-negative");
  OscGains g;
  g.kp_pos.setConstant(kp_pos);
  g.kp_rot.setConstant(kp_rot);
  g.kv_pos.setConstant(2.0 * damping_ratio * std::sqrt(kp_pos));
  g.kv_rot.setConstant(2.0 * damping_ratio * std::sqrt(kp_rot));
  return g;
}

OscGains TeleopGains() { return OscGains::FromStiffness(150.0, 250.0, 1.0); }
OscGains HighGains() { return OscGains::FromStiffness(300.0, 400.0, 1.0); }
OscGains SimHighGains() { return OscGains::FromStiffness(2000.0, 2000.0, 0.75); }

GainsSetting GainsSetting::Parse(const std::string& name) {
  GainsSetting g;
  g.name = name;
  if (name == "teleop") return g;
  if (name == "high") {
    g.preset = Preset::kHigh;
    return g;
  }
  if (name == "sim") {
    g.preset = Preset::kSim;
    return g;
  }
  // "<Kp>" (critically damped) or "<Kp>:<damping ratio>".
  const size_t colon = name.find(':');
  const std::string kp_text = name.substr(0, colon);
  const std::string zeta_text = colon == std::string::npos ? "1" : name.substr(colon + 1);
  double kp = 0, zeta = 0;
  size_t kp_used = 0, zeta_used = 0;
  try {
    kp = std::stod(kp_text, &kp_used);
    zeta = std::stod(zeta_text, &zeta_used);
  } catch (const std::exception&) {
    kp_used = zeta_used = 0;
  }
  SAIL_THROW_UNLESS(kp_used == kp_text.size() && kp_used > 0 && kp > 0 && std::isfinite(kp) &&
                        zeta_used == zeta_text.size() && zeta_used > 0 && zeta > 0 &&
                        std::isfinite(zeta),
                    "controller gains must be teleop, high, sim, a positive stiffness Kp or "
                    "Kp:damping_ratio (e.g. 3000:0.5), got '"
                        << name << "'");
  g.preset = Preset::kStiffness;
  g.kp = kp;
  g.damping_ratio = zeta;
  return g;
}

OscGains GainsSetting::Gains() const {
  switch (preset) {
    case Preset::kTeleop:
      return TeleopGains();
    case Preset::kHigh:
      return HighGains();
    case Preset::kSim:
      return SimHighGains();
    case Preset::kStiffness:
      return OscGains::FromStiffness(kp, kp, damping_ratio);
  }
  return TeleopGains();
}

OscGains GainsByName(const std::string& name) { return GainsSetting::Parse(name).Gains(); }

Eigen::Vector3d OrientationError(const Eigen::Matrix3d& target, const Eigen::Matrix3d& current) {
  const Eigen::AngleAxisd aa(target * current.transpose());
  return aa.axis() * aa.angle();
}

Matrix6d DampedInverse(const Matrix6d& a, double damping, double* min_eigenvalue) {
  Eigen::SelfAdjointEigenSolver<Matrix6d> eig(a);
  const Vector6d l = eig.eigenvalues().cwiseMax(0.0);
  if (min_eigenvalue) *min_eigenvalue = l.minCoeff();
  const Vector6d inv = l.cwiseQuotient((l.cwiseProduct(l).array() + damping * damping).matrix());
  return eig.eigenvectors() * inv.asDiagonal() * eig.eigenvectors().transpose();
}

OperationalSpaceController::OperationalSpaceController(const robots::RobotModel& model,
                                                       const OscGains& gains,
                                                       const OscLimits& limits,
                                                       const Eigen::VectorXd& posture_q)
    : model_(model), gains_(gains), limits_(limits), posture_q_(posture_q) {
  SAIL_THROW_UNLESS(posture_q.size() == model.dof(),
                    "OSC posture has " << posture_q.size() << " values, robot '" << model.name()
                                       << "' has " << model.dof() << " joints");
  SAIL_THROW_UNLESS(limits.effort_scale > 0 && limits.effort_scale <= 1,
                    "OSC effort_scale must be in (0, 1]");
}

void OperationalSpaceController::Reset() { have_previous_ = false; }

OperationalSpaceController::TaskSpace OperationalSpaceController::TaskSpaceAt(
    const Eigen::VectorXd& q) const {
  TaskSpace t;
  t.j = model_.TipJacobian(q);
  t.m = model_.MassMatrix(q);
  const Eigen::MatrixXd m_inv_jt = t.m.ldlt().solve(t.j.transpose());
  t.lambda = DampedInverse(t.j * m_inv_jt, limits_.singular_damping, &t.min_lambda_inv_eigenvalue);
  // Dynamically consistent inverse: J_bar = M^-1 J^T Lambda.
  t.j_bar = m_inv_jt * t.lambda;
  return t;
}

Matrix6d OperationalSpaceController::Lambda(const Eigen::VectorXd& q) const {
  return TaskSpaceAt(q).lambda;
}

Eigen::MatrixXd OperationalSpaceController::NullSpaceProjector(const Eigen::VectorXd& q) const {
  const TaskSpace t = TaskSpaceAt(q);
  return Eigen::MatrixXd::Identity(model_.dof(), model_.dof()) -
         t.j.transpose() * t.j_bar.transpose();
}

Eigen::VectorXd OperationalSpaceController::Compute(const Eigen::VectorXd& q,
                                                    const Eigen::VectorXd& qd,
                                                    const OscTarget& target, double dt_s) {
  const int n = model_.dof();
  SAIL_THROW_UNLESS(
      q.size() == n && qd.size() == n,
      "OSC: state has " << q.size() << "/" << qd.size() << " values, robot has " << n << " joints");
  SAIL_THROW_UNLESS(q.allFinite() && qd.allFinite(), "OSC: state is not finite");
  SAIL_THROW_UNLESS(target.pose.matrix().allFinite() && target.twist.allFinite(),
                    "OSC: target is not finite");
  SAIL_THROW_UNLESS(dt_s > 0, "OSC: dt_s must be positive");

  // Kinematics and dynamics at q: the same pieces Lambda() and
  // NullSpaceProjector() give.
  const TaskSpace ts = TaskSpaceAt(q);
  const robots::Jacobian& j = ts.j;
  const Eigen::MatrixXd& m = ts.m;
  const Matrix6d& lambda = ts.lambda;
  diagnostics_.min_lambda_inv_eigenvalue = ts.min_lambda_inv_eigenvalue;
  const Eigen::Isometry3d pose = model_.TipPose(q);
  const Vector6d twist = j * qd;

  // Task-space errors: position and orientation separately, each with its gains.
  Vector6d error;
  error.head<3>() = target.pose.translation() - pose.translation();
  error.tail<3>() = OrientationError(target.pose.linear(), pose.linear());
  diagnostics_.error = error;
  // Bound the speed the law drives at (OscLimits::max_speed_m_s).
  const double max_pos_m = MaxError(gains_.kp_pos, gains_.kv_pos, limits_.max_speed_m_s);
  const double max_rot_rad =
      MaxError(gains_.kp_rot, gains_.kv_rot, limits_.max_angular_speed_rad_s);
  diagnostics_.speed_limited =
      error.head<3>().norm() > max_pos_m || error.tail<3>().norm() > max_rot_rad;
  error.head<3>() = ClampNorm(error.head<3>(), max_pos_m);
  error.tail<3>() = ClampNorm(error.tail<3>(), max_rot_rad);
  const Eigen::Vector3d v_ff = ClampNorm(target.twist.head<3>(), limits_.max_speed_m_s);
  const Eigen::Vector3d w_ff = ClampNorm(target.twist.tail<3>(), limits_.max_angular_speed_rad_s);
  Vector6d accel;
  accel.head<3>() = gains_.kp_pos.cwiseProduct(error.head<3>()) +
                    gains_.kv_pos.cwiseProduct(v_ff - twist.head<3>());
  accel.tail<3>() = gains_.kp_rot.cwiseProduct(error.tail<3>()) +
                    gains_.kv_rot.cwiseProduct(w_ff - twist.tail<3>());
  Eigen::VectorXd tau = j.transpose() * (lambda * accel);

  // Posture in the null space of the task.
  const Eigen::VectorXd posture = m * (gains_.kp_null * (posture_q_ - q) - gains_.kv_null * qd);
  tau += posture - j.transpose() * (ts.j_bar.transpose() * posture);

  // Joint-limit avoidance: a spring pushing out of the margin near each limit.
  const auto& lim = model_.limits();
  for (int i = 0; i < n; ++i) {
    const double to_lower = q[i] - lim.lower_rad[i], to_upper = lim.upper_rad[i] - q[i];
    double push = 0.0;
    if (to_lower < limits_.joint_margin_rad) push += limits_.joint_margin_rad - to_lower;
    if (to_upper < limits_.joint_margin_rad) push -= limits_.joint_margin_rad - to_upper;
    if (push != 0.0)
      tau[i] += m(i, i) * (limits_.joint_limit_gain * push -
                           2.0 * std::sqrt(limits_.joint_limit_gain) * qd[i]);
  }

  // Gravity and Coriolis compensation.
  tau += model_.GravityTorques(q) + model_.CoriolisTorques(q, qd);

  // Torque-rate, then torque limits.
  diagnostics_.rate_limited = diagnostics_.effort_limited = false;
  if (have_previous_ && std::isfinite(limits_.torque_rate_nm_s)) {
    const double max_step = limits_.torque_rate_nm_s * dt_s;
    const Eigen::VectorXd limited = tau.cwiseMax((previous_tau_.array() - max_step).matrix())
                                        .cwiseMin((previous_tau_.array() + max_step).matrix());
    diagnostics_.rate_limited = (limited - tau).cwiseAbs().maxCoeff() > 0;
    tau = limited;
  }
  const Eigen::VectorXd effort = limits_.effort_scale * lim.effort_nm;
  const Eigen::VectorXd clamped = tau.cwiseMax(-effort).cwiseMin(effort);
  diagnostics_.effort_limited = (clamped - tau).cwiseAbs().maxCoeff() > 0;
  previous_tau_ = clamped;
  have_previous_ = true;
  return clamped;
}

}  // namespace sail::controller
