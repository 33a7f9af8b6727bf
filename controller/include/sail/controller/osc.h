// Operational-space control of a 6-D tool pose with a desired twist
// (Khatib's formulation, as in the SAIL paper's appendix):
//   tau = J^T Lambda (Kp e + Kv (v_d - J qd)) + N^T tau_posture + tau_limits + C qd + g
// with Lambda = (J M^-1 J^T)^-1 inverted robustly near singularities, the
// dynamically consistent null-space projector N, a posture term, joint-limit
// avoidance, and torque and torque-rate limits.
//
// Frames: poses, twists and the result are in the model's base frame.
// Units: m, rad, s, N m. A pure control law: no I/O, no DDS.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <limits>
#include <string>

#include "sail/robots/robot_model.h"

namespace sail::controller {

using Vector6d = Eigen::Matrix<double, 6, 1>;
using Matrix6d = Eigen::Matrix<double, 6, 6>;

struct OscGains {
  Eigen::Vector3d kp_pos{300, 300, 300};  // 1/s^2 (Lambda makes them accelerations)
  Eigen::Vector3d kp_rot{400, 400, 400};
  Eigen::Vector3d kv_pos{34.6, 34.6, 34.6};  // 1/s
  Eigen::Vector3d kv_rot{40.0, 40.0, 40.0};
  double kp_null = 10.0;  // posture stiffness, 1/s^2 (scaled by M)
  double kv_null = 6.3;   // posture damping, 1/s

  // Kv = 2 zeta sqrt(Kp) on every axis.
  static OscGains FromStiffness(double kp_pos, double kp_rot, double damping_ratio);
};

// The paper's gains. Real robot: demonstrations 150/250, SAIL 300/400
// (position/rotation, critically damped); simulation: Kp 1000-3000 with
// damping ratio 0.5-1 (Table "Controller and SAIL parameters").
OscGains TeleopGains();   // low gain: the controller demonstrations were recorded with
OscGains HighGains();     // SAIL's execution controller (300/400)
OscGains SimHighGains();  // simulated benchmark (Stack / Mug Cleanup): Kp 2000, damping 0.75

// Gains chosen by name, parsed once where the name enters (a method, a
// protocol file, --gain): "teleop", "high", "sim" (the presets above), a
// stiffness Kp (N/m and Nm/rad, critically damped) or "Kp:zeta" with a
// damping ratio zeta (e.g. "3000:0.5", the paper's Lift).
struct GainsSetting {
  enum class Preset { kTeleop, kHigh, kSim, kStiffness };
  Preset preset = Preset::kTeleop;
  double kp = 0.0, damping_ratio = 1.0;  // kStiffness only
  std::string name = "teleop";           // as written, for reports and records

  // Throws sail::Error naming the accepted forms for anything else.
  static GainsSetting Parse(const std::string& name);
  OscGains Gains() const;
  // Stiffer than the demonstrations' teleop gains (what tracks with a
  // feed-forward twist and what a protocol's SAIL gains replace).
  bool high_gain() const { return preset != Preset::kTeleop; }
  // The same gains (names may differ: "1000" and "1000:1").
  bool operator==(const GainsSetting& o) const {
    return preset == o.preset && kp == o.kp && damping_ratio == o.damping_ratio;
  }
  bool operator!=(const GainsSetting& o) const { return !(*this == o); }
};

// GainsSetting::Parse(name).Gains().
OscGains GainsByName(const std::string& name);

struct OscLimits {
  double singular_damping = 0.02;   // damping of the Lambda^-1 inversion (eigenvalue floor, 1/kg)
  double joint_margin_rad = 0.15;   // joint-limit avoidance acts this close to a limit
  double joint_limit_gain = 100.0;  // 1/s^2, scaled by M's diagonal
  // |dtau/dt| bound per joint; unbounded by default. The Franka's is 1000 N m/s,
  // but rate-limiting a high-gain law on a target step lags it into
  // oscillation (seen here): enable it for smooth references only.
  double torque_rate_nm_s = std::numeric_limits<double>::infinity();
  double effort_scale = 1.0;  // fraction of the URDF effort limit to allow
  // Cartesian speeds the law may drive the tool at (the Franka Panda's
  // documented limits). A target so far away that Kp e would settle faster
  // than this (|e| > v_max min(Kv / Kp)) is taken as that distance along
  // its direction, and the feed-forward twist is capped the same way: a
  // jumping reference then moves the arm at the robot's speed instead of
  // swinging it at its torque limits. Normal tracking errors (mm to cm)
  // are far below the bound.
  double max_speed_m_s = 1.7;
  double max_angular_speed_rad_s = 2.5;
};

struct OscTarget {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();  // tool frame, base frame
  Vector6d twist = Vector6d::Zero();                       // [v; w] feed-forward, base frame
};

struct OscDiagnostics {
  Vector6d error = Vector6d::Zero();  // [position m; orientation rad]
  double min_lambda_inv_eigenvalue = 0.0;
  bool rate_limited = false, effort_limited = false;
  bool speed_limited = false;  // the error was shortened (OscLimits::max_speed_m_s)
};

// Orientation error: the rotation vector that turns `current` into `target`,
// in the frame both are expressed in (log(R_t R_c^T)).
Eigen::Vector3d OrientationError(const Eigen::Matrix3d& target, const Eigen::Matrix3d& current);

// (A)^-1 of a symmetric positive semi-definite matrix with eigenvalues
// floored smoothly: lambda / (lambda^2 + damping^2).
Matrix6d DampedInverse(const Matrix6d& a, double damping, double* min_eigenvalue = nullptr);

class OperationalSpaceController {
 public:
  // `model` must outlive the controller; `posture_q` is the null-space rest pose.
  OperationalSpaceController(const robots::RobotModel& model, const OscGains& gains,
                             const OscLimits& limits, const Eigen::VectorXd& posture_q);

  // Torques for state (q, qd) and `target`, one control period dt_s after the
  // previous call (for the torque-rate limit). Throws sail::Error on inputs of
  // the wrong size or non-finite values.
  Eigen::VectorXd Compute(const Eigen::VectorXd& q, const Eigen::VectorXd& qd,
                          const OscTarget& target, double dt_s);

  // Forgets the previous torque (the rate limit restarts from the next call).
  void Reset();
  void set_gains(const OscGains& gains) { gains_ = gains; }
  const OscGains& gains() const { return gains_; }
  const OscDiagnostics& diagnostics() const { return diagnostics_; }

  // The pieces Compute uses, exposed for tests: Lambda and the null-space
  // projector N (tau_null = N tau_posture) at q.
  Matrix6d Lambda(const Eigen::VectorXd& q) const;
  Eigen::MatrixXd NullSpaceProjector(const Eigen::VectorXd& q) const;

 private:
  // J, M, Lambda and J_bar at q, computed once for every use.
  struct TaskSpace {
    robots::Jacobian j;
    Eigen::MatrixXd m, j_bar;
    Matrix6d lambda;
    double min_lambda_inv_eigenvalue = 0.0;
  };
  TaskSpace TaskSpaceAt(const Eigen::VectorXd& q) const;

  const robots::RobotModel& model_;
  OscGains gains_;
  OscLimits limits_;
  Eigen::VectorXd posture_q_;
  Eigen::VectorXd previous_tau_;
  bool have_previous_ = false;
  OscDiagnostics diagnostics_;
};

}  // namespace sail::controller
