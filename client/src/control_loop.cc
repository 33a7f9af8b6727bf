#include "sail/client/control_loop.h"

#include <pthread.h>
#include <sched.h>
#include <algorithm>

#include <chrono>
#include <cmath>
#include <exception>
#include <fstream>
#include <sstream>
#include <thread>

#include "sail/common/check.h"

namespace sail::client {

Eigen::VectorXd ToVector(const std::vector<double>& v) {
  return Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size()));
}

Eigen::Isometry3d ToolPose(const protocol::RobotStateMsg& s) {
  Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
  p.translation() = Eigen::Vector3d(s.ee_position_m[0], s.ee_position_m[1], s.ee_position_m[2]);
  p.linear() = Eigen::Quaterniond(s.ee_orientation_xyzw[3], s.ee_orientation_xyzw[0],
                                  s.ee_orientation_xyzw[1], s.ee_orientation_xyzw[2])
                   .toRotationMatrix();
  return p;
}

// ------------------------------------------------------------ targets

TrajectoryTarget::TrajectoryTarget(std::vector<controller::TimedPose> waypoints,
                                   std::vector<double> widths, double speed_factor,
                                   bool feed_forward, std::vector<double> gripper_times_s)
    : spline_([&] {
        SAIL_THROW_UNLESS(speed_factor > 0, "speed factor must be positive, got " << speed_factor);
        SAIL_THROW_UNLESS(!waypoints.empty(), "a trajectory needs at least one waypoint");
        std::vector<controller::TimedPose> scaled = waypoints;
        for (auto& w : scaled) w.t_s = (w.t_s - waypoints.front().t_s) * speed_factor;
        return controller::PoseSpline(std::move(scaled));
      }()),
      widths_m_(std::move(widths)),
      feed_forward_(feed_forward) {
  if (gripper_times_s.empty()) {
    for (const auto& w : spline_.waypoints()) times_s_.push_back(w.t_s);
    SAIL_THROW_UNLESS(widths_m_.empty() || widths_m_.size() == times_s_.size(),
                      "trajectory has " << times_s_.size() << " poses but " << widths_m_.size()
                                        << " gripper widths");
    return;
  }
  SAIL_THROW_UNLESS(gripper_times_s.size() == widths_m_.size(),
                    "trajectory has " << widths_m_.size() << " gripper widths but "
                                      << gripper_times_s.size() << " gripper times");
  for (size_t k = 0; k < gripper_times_s.size(); ++k) {
    SAIL_THROW_UNLESS(std::isfinite(gripper_times_s[k]) &&
                          (k == 0 || gripper_times_s[k] >= gripper_times_s[k - 1]),
                      "trajectory gripper time " << k << " (" << gripper_times_s[k]
                                                 << " s) is not finite and ascending");
    // On the spline's clock: from the first waypoint, scaled by c.
    times_s_.push_back((gripper_times_s[k] - waypoints.front().t_s) * speed_factor);
  }
}

ControlTarget TrajectoryTarget::At(double t_s) {
  ControlTarget c;
  c.pose = spline_.Pose(t_s);
  if (feed_forward_) c.twist = spline_.Twist(t_s);
  if (!widths_m_.empty()) {
    const auto it = std::upper_bound(times_s_.begin(), times_s_.end(), t_s);
    const size_t i = it == times_s_.begin() ? 0 : static_cast<size_t>(it - times_s_.begin()) - 1;
    c.gripper.width_m = widths_m_[i];
  }
  return c;
}

void LoadTrajectoryCsv(const std::string& path, std::vector<controller::TimedPose>* poses,
                       std::vector<double>* widths) {
  std::ifstream in(path);
  SAIL_THROW_UNLESS(in.good(), "trajectory '" << path << "' cannot be read");
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    if (line.empty() || line[0] == '#' || (number == 1 && line.find_first_of("0123456789-") != 0))
      continue;
    std::stringstream row(line);
    std::vector<double> v;
    std::string cell;
    while (std::getline(row, cell, ',')) {
      try {
        v.push_back(std::stod(cell));
      } catch (const std::exception&) {
        SAIL_THROW("trajectory '" << path << "', line " << number << ": '" << cell
                                  << "' is not a number");
      }
    }
    SAIL_THROW_UNLESS(v.size() == 8 || v.size() == 9,
                      "trajectory '" << path << "', line " << number << ": expected "
                                     << "t_s,x,y,z,qx,qy,qz,qw[,gripper_width_m], got " << v.size()
                                     << " values");
    controller::TimedPose p;
    p.t_s = v[0];
    p.pose.translation() = Eigen::Vector3d(v[1], v[2], v[3]);
    const Eigen::Quaterniond q(v[7], v[4], v[5], v[6]);
    SAIL_THROW_UNLESS(std::abs(q.norm() - 1.0) < 1e-3, "trajectory '"
                                                           << path << "', line " << number
                                                           << ": quaternion is not unit length");
    p.pose.linear() = q.normalized().toRotationMatrix();
    poses->push_back(p);
    if (v.size() == 9) widths->push_back(v[8]);
  }
  SAIL_THROW_UNLESS(!poses->empty(), "trajectory '" << path << "' has no rows");
  SAIL_THROW_UNLESS(widths->empty() || widths->size() == poses->size(),
                    "trajectory '" << path << "': gripper widths on some rows only");
}

// ------------------------------------------------------------ statistics

void TrackingStats::Add(const controller::Vector6d& e) {
  ++samples;
  const double p = e.head<3>().norm(), r = e.tail<3>().norm();
  sum_sq_pos_m2 += p * p;
  sum_sq_rot_rad2 += r * r;
  max_pos_m = std::max(max_pos_m, p);
  max_rot_rad = std::max(max_rot_rad, r);
}

double TrackingStats::rms_pos_m() const {
  return samples ? std::sqrt(sum_sq_pos_m2 / samples) : 0.0;
}
double TrackingStats::rms_rot_rad() const {
  return samples ? std::sqrt(sum_sq_rot_rad2 / samples) : 0.0;
}

// ------------------------------------------------------------ loop

protocol::JointCommandMsg ToJointCommand(const ArmCommand& command, int64_t tick, double stamp_s) {
  protocol::JointCommandMsg c;
  c.tick = tick;
  c.stamp_s = stamp_s;
  c.tau_nm.assign(command.tau_nm.data(), command.tau_nm.data() + command.tau_nm.size());
  c.gripper_width_m = command.gripper.width_m;
  c.gripper_speed_m_s = command.gripper.speed_m_s;
  c.gripper_force_n = command.gripper.force_n;
  return c;
}

ControlLoop::ControlLoop(RobotInterface* robot, const robots::RobotModel* model,
                         controller::OperationalSpaceController* osc, TargetProvider* targets)
    : robot_(robot), model_(model), osc_(osc), targets_(targets) {}

protocol::JointCommandMsg ControlLoop::Step(const protocol::RobotStateMsg& s, double dt_s,
                                            TrackingStats* stats) {
  const Eigen::VectorXd q = ToVector(s.q_rad), qd = ToVector(s.qd_rad_s);
  const Eigen::Isometry3d reached = ToolPose(s);
  if (!started_) {
    // The base pose follows from the state: world tool pose = base * FK(q).
    base_ = reached * model_->TipPose(q).inverse();
    t0_s_ = s.stamp_s;
    targets_->Start(reached);
    osc_->Reset();
    log_.clear();
    started_ = true;
  }
  const double t = s.stamp_s - t0_s_;
  const ControlTarget target = targets_->At(t);
  protocol::JointCommandMsg c =
      ToJointCommand(ControlStep(*osc_, base_, q, qd, target, dt_s), s.tick, s.stamp_s);
  // Tracking error of the state against the target for this instant.
  controller::Vector6d error;
  error.head<3>() = target.pose.translation() - reached.translation();
  error.tail<3>() = controller::OrientationError(target.pose.linear(), reached.linear());
  stats->Add(error);
  const auto& lim = model_->limits();
  for (int i = 0; i < q.size(); ++i)
    if (q[i] < lim.lower_rad[i] + 0.002 || q[i] > lim.upper_rad[i] - 0.002)
      ++stats->joint_limit_hits;
  if (s.safe_stop && stats->samples > 1) ++stats->safe_stop_states;
  log_.push_back({t, target.pose.translation(), reached.translation(), s.gripper_width_m});
  return c;
}

TrackingStats ControlLoop::RunLockstep(double duration_s) {
  TrackingStats stats;
  started_ = false;
  protocol::RobotStateMsg s;
  double last_stamp = -1;
  int silent = 0;
  while (true) {
    if (!robot_->read(&s, 1.0)) {
      // The state or our command was lost: answer again, then give up.
      SAIL_THROW_UNLESS(++silent < 10,
                        "control loop: no new robot state for 10 s (has the episode ended, or "
                        "the server gone?)");
      robot_->RepeatLast();
      continue;
    }
    silent = 0;
    if (started_ && s.stamp_s - t0_s_ >= duration_s - 1e-9) break;
    const double dt = last_stamp < 0 ? 0.001 : std::max(1e-4, s.stamp_s - last_stamp);
    last_stamp = s.stamp_s;
    robot_->write(Step(s, dt, &stats));
  }
  return stats;
}

TrackingStats ControlLoop::RunRealTime(double duration_s, double rate_hz) {
  SAIL_THROW_UNLESS(rate_hz > 0 && rate_hz <= 2000, "control rate must be in (0, 2000] Hz");
  TrackingStats stats;
  started_ = false;
  std::exception_ptr failure;
  // The loop runs on a thread of its own (real-time priority where the
  // process may have it), so a caller's other work never delays a tick.
  std::thread worker([&] {
    sched_param param{};
    param.sched_priority = 80;
    pthread_setschedparam(pthread_self(), SCHED_FIFO, &param);  // best effort: needs the privilege
    try {
      using Clock = std::chrono::steady_clock;
      const auto period =
          std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(1.0 / rate_hz));
      const auto start = Clock::now();
      auto next = start, previous = start;
      protocol::RobotStateMsg s;
      bool have_state = false;
      while (Clock::now() - start < std::chrono::duration<double>(duration_s)) {
        if (robot_->read(&s, 0.0)) have_state = true;
        const auto now = Clock::now();
        if (have_state) {
          const double dt = std::chrono::duration<double>(now - previous).count();
          if (started_) stats.periods_s.push_back(dt);
          robot_->write(Step(s, std::max(dt, 1e-4), &stats));
        }
        previous = now;
        next += period;
        std::this_thread::sleep_until(next);
      }
    } catch (...) {
      failure = std::current_exception();
    }
  });
  worker.join();
  if (failure) std::rethrow_exception(failure);
  return stats;
}

}  // namespace sail::client
