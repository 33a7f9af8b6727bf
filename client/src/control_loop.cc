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
#include "sail/policy/observation_keys.h"

namespace sail::client {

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

ControlLoop::ControlLoop(RobotEpisode* episode, std::vector<TargetProvider*> targets,
                         ControlLoopOptions options)
    : episode_(episode), targets_(std::move(targets)), options_(std::move(options)) {
  SAIL_THROW_UNLESS(episode_ != nullptr, "control loop: no episode");
  SAIL_THROW_UNLESS(static_cast<int>(targets_.size()) == episode_->num_arms(),
                    "control loop: " << targets_.size() << " target provider(s) for "
                                     << episode_->num_arms() << " arm(s) of world '"
                                     << episode_->world_name() << "'");
  SAIL_THROW_UNLESS(options_.joint_limits.empty() ||
                        static_cast<int>(options_.joint_limits.size()) == episode_->num_arms(),
                    "control loop: joint limits for " << options_.joint_limits.size()
                                                      << " arm(s), the episode has "
                                                      << episode_->num_arms());
}

TrackingStats ControlLoop::RunHere(double duration_s) {
  TrackingStats stats;
  log_.clear();
  const size_t arms = targets_.size();
  const double t0_s = episode_->time_s();
  {
    const worlds::DemoObservation first = episode_->Observe();
    for (size_t i = 0; i < arms; ++i) targets_[i]->Start(first.arms[i].tcp_pose);
  }
  std::vector<ControlTarget> targets(arms);
  using Clock = std::chrono::steady_clock;
  auto previous = Clock::now();
  while (!episode_->done()) {
    const double t_s = episode_->time_s() - t0_s;
    if (t_s >= duration_s - 1e-9) break;
    // The targets for this instant, and how far the arms are from them.
    const worlds::DemoObservation o = episode_->Observe();
    for (size_t i = 0; i < arms; ++i) {
      targets[i] = targets_[i]->At(t_s);
      const Eigen::Isometry3d& reached = o.arms[i].tcp_pose;
      controller::Vector6d error;
      error.head<3>() = targets[i].pose.translation() - reached.translation();
      error.tail<3>() = controller::OrientationError(targets[i].pose.linear(), reached.linear());
      stats.Add(error);
      log_.push_back({t_s, static_cast<int>(i), targets[i].pose.translation(),
                      reached.translation(), o.arms[i].gripper_width_m});
    }
    // Near-contacts with the joint limits.
    if (!options_.joint_limits.empty()) {
      const ObservationValues values = episode_->ObserveValues(nullptr);
      for (size_t i = 0; i < arms; ++i) {
        const Eigen::VectorXd& q = values.at(policy::ArmKeyPrefix(i) + "joint_pos");
        const robots::JointLimits& lim = options_.joint_limits[i];
        SAIL_THROW_UNLESS(q.size() == lim.lower_rad.size(), "control loop: arm "
                                                                << i << " reports " << q.size()
                                                                << " joints, its limits have "
                                                                << lim.lower_rad.size());
        for (Eigen::Index j = 0; j < q.size(); ++j)
          if (q[j] < lim.lower_rad[j] + 0.002 || q[j] > lim.upper_rad[j] - 0.002)
            ++stats.joint_limit_hits;
      }
    }
    // One control period: the episode turns the targets into torques.
    episode_->Step(targets);
    if (options_.measure_periods) {
      const auto now = Clock::now();
      stats.periods_s.push_back(std::chrono::duration<double>(now - previous).count());
      previous = now;
    }
  }
  return stats;
}

TrackingStats ControlLoop::Run(double duration_s) {
  SAIL_THROW_UNLESS(duration_s >= 0, "control loop: duration must be >= 0 s, got " << duration_s);
  if (!options_.measure_periods) return RunHere(duration_s);
  TrackingStats stats;
  std::exception_ptr failure;
  // On a thread of its own (real-time priority where the process may have
  // it), so the caller's other work never delays a period.
  std::thread worker([&] {
    sched_param param{};
    param.sched_priority = 80;
    pthread_setschedparam(pthread_self(), SCHED_FIFO, &param);  // best effort: needs the privilege
    try {
      stats = RunHere(duration_s);
    } catch (...) {
      failure = std::current_exception();
    }
  });
  worker.join();
  if (failure) std::rethrow_exception(failure);
  return stats;
}

}  // namespace sail::client
