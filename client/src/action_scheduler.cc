#include "sail/client/action_scheduler.h"

#include <algorithm>
#include <cmath>

#include "sail/common/check.h"
#include "sail/policy/action_encoding.h"

namespace sail::client {
namespace {

constexpr double kTimeEps = 1e-9;
using policy::kActionDimsPerArm;
using policy::kGripperIndex;

}  // namespace

double IntervalFor(double c, double demo_interval_s, double lb_s) {
  SAIL_THROW_UNLESS(demo_interval_s > 0 && lb_s >= 0 && std::isfinite(lb_s),
                    "IntervalFor: demo interval must be > 0 and the lower bound >= 0");
  SAIL_THROW_UNLESS(c > 0 && std::isfinite(c),
                    "IntervalFor: speed factor " << c << " (must be > 0)");
  return std::max(c * demo_interval_s, lb_s);
}

std::vector<double> IntervalsFor(const Eigen::VectorXd& c, double demo_interval_s, double lb_s) {
  SAIL_THROW_UNLESS(demo_interval_s > 0 && lb_s >= 0 && std::isfinite(lb_s),
                    "IntervalsFor: demo interval must be > 0 and the lower bound >= 0");
  std::vector<double> out;
  // The interval from action j to action j + 1 takes the speed of action j + 1.
  for (Eigen::Index j = 1; j < c.size(); ++j) {
    SAIL_THROW_UNLESS(c[j] > 0 && std::isfinite(c[j]),
                      "IntervalsFor: speed factor " << j << " is " << c[j] << " (must be > 0)");
    out.push_back(IntervalFor(c[j], demo_interval_s, lb_s));
  }
  return out;
}

double IntervalLowerBound(double delay_s, int pred_horizon, int cond_horizon) {
  SAIL_THROW_UNLESS(pred_horizon > cond_horizon && cond_horizon >= 0,
                    "IntervalLowerBound: needs H_p > H_c >= 0 (got " << pred_horizon << ", "
                                                                     << cond_horizon << ")");
  SAIL_THROW_UNLESS(delay_s >= 0 && std::isfinite(delay_s), "IntervalLowerBound: bad delay");
  return delay_s / (pred_horizon - cond_horizon);
}

double NextObservationTime(double t_obs_s, const std::vector<double>& intervals_s, int action_steps,
                           int cond_horizon, double delay_s, double min_period_s) {
  const int n = static_cast<int>(intervals_s.size()) + 1;  // actions in the chunk
  double after_steps = 0.0, before_tail = 0.0;
  for (int j = 0; j + 1 < n; ++j) {
    if (j < action_steps) after_steps += intervals_s[static_cast<size_t>(j)];
    if (j < n - cond_horizon) before_tail += intervals_s[static_cast<size_t>(j)];
  }
  return t_obs_s + std::max(min_period_s, std::min(after_steps, before_tail - delay_s));
}

ActionScheduler::ActionScheduler(ScheduleConfig config) : config_(config) {
  SAIL_THROW_UNLESS(config_.num_arms >= 1 && config_.demo_interval_s > 0,
                    "ActionScheduler: needs at least one arm and a positive demo interval");
}

void ActionScheduler::Start(const std::vector<Eigen::Isometry3d>& poses,
                            const std::vector<double>& widths_m) {
  SAIL_THROW_UNLESS(static_cast<int>(poses.size()) == config_.num_arms &&
                        static_cast<int>(widths_m.size()) == config_.num_arms,
                    "ActionScheduler::Start: one pose and width per arm");
  start_poses_ = poses;
  start_widths_m_ = widths_m;
  plan_.clear();
  splines_.clear();
  stats_ = ScheduleStats{};
  progress_.clear();
  now_s_ = 0.0;
  last_arrival_s_ = -1e300;
  exhausted_ = false;
}

Eigen::VectorXd ActionScheduler::InterpolatedAction(double t_s) const {
  Eigen::VectorXd a(kActionDimsPerArm * config_.num_arms);
  for (int i = 0; i < config_.num_arms; ++i) {
    const ArmTarget target = Target(i, t_s);
    policy::PackAction(target.pose, target.gripper_width_m, a.data() + kActionDimsPerArm * i);
  }
  return a;
}

double ActionScheduler::ProgressAt(double t_s) const {
  if (progress_.empty() || t_s <= progress_.front().first) return 0.0;
  if (t_s >= progress_.back().first) return progress_.back().second;
  const auto after = std::upper_bound(progress_.begin(), progress_.end(), t_s,
                                      [](double t, const auto& p) { return t < p.first; });
  const auto before = std::prev(after);
  const double span = after->first - before->first;
  const double s = span > 0 ? (t_s - before->first) / span : 1.0;
  return before->second + s * (after->second - before->second);
}

// Each action's time from t_obs (action 0 first_interval_s after it).
std::vector<double> ActionScheduler::NominalTimes(double t_obs_s, Eigen::Index n,
                                                  const std::vector<double>& intervals_s,
                                                  double first_interval_s) {
  std::vector<double> nominal_s(static_cast<size_t>(n));
  double t = t_obs_s;
  for (Eigen::Index j = 0; j < n; ++j) {
    t += j > 0 ? intervals_s[static_cast<size_t>(j - 1)] : first_interval_s;
    nominal_s[static_cast<size_t>(j)] = t;
  }
  return nominal_s;
}

// How much later than its times from t_obs a chunk arriving at t_arrive is
// placed. At arrival: action 0 starts then. Latency-aware placement assumes
// the robot kept executing a plan while the chunk was on its way, and skips
// what it executed. Motion that never happened (the robot held) or happened
// at other intervals than this chunk's must not be skipped by time: the
// chunk is shifted so that its progress at t_arrive is the robot's (its
// action j stands for j actions of motion past the observation, commanded,
// or j + 1, reached).
double ActionScheduler::Shift(double t_obs_s, double t_arrive_s,
                              const std::vector<double>& nominal_s,
                              const std::vector<double>& intervals_s,
                              double first_interval_s) const {
  if (config_.placement != ChunkPlacement::kLatencyAware) return t_arrive_s - t_obs_s;
  const auto n = static_cast<Eigen::Index>(nominal_s.size());
  const double steps_before_first = first_interval_s > 0 ? 1.0 : 0.0;
  const double flown = ProgressAt(t_arrive_s) - ProgressAt(t_obs_s);  // actions, >= 0
  // When this chunk's own timing reaches that progress: through (t_obs,
  // 0) and (nominal_j, j + steps_before_first), the last interval beyond.
  double reached_s = t_obs_s, reached = 0.0;
  for (Eigen::Index j = 0; j < n && reached < flown; ++j) {
    const double t = nominal_s[static_cast<size_t>(j)];
    const double q = static_cast<double>(j) + steps_before_first;
    if (q <= reached) continue;
    reached_s = q >= flown ? reached_s + (t - reached_s) * (flown - reached) / (q - reached) : t;
    reached = std::min(q, flown);
  }
  if (reached < flown) {
    const double last_s = n > 1                  ? intervals_s[static_cast<size_t>(n - 2)]
                          : first_interval_s > 0 ? first_interval_s
                                                 : config_.demo_interval_s;
    reached_s += (flown - reached) * last_s;
  }
  return t_arrive_s - reached_s;
}

std::vector<double> ActionScheduler::ChunkTimes(double t_obs_s, double t_arrive_s, int rows,
                                                const std::vector<double>& intervals_s,
                                                double first_interval_s) const {
  SAIL_THROW_UNLESS(rows >= 1 && static_cast<int>(intervals_s.size()) >= rows - 1,
                    "ActionScheduler: " << rows << " actions need " << rows - 1 << " intervals");
  std::vector<double> times_s = NominalTimes(t_obs_s, rows, intervals_s, first_interval_s);
  const double shift_s = Shift(t_obs_s, t_arrive_s, times_s, intervals_s, first_interval_s);
  for (double& t : times_s) t += shift_s;
  return times_s;
}

std::vector<double> ActionScheduler::AddChunk(double t_obs_s, double t_arrive_s,
                                              const Eigen::MatrixXd& actions,
                                              const std::vector<double>& intervals_s,
                                              const std::vector<bool>& critical,
                                              double first_interval_s) {
  const Eigen::Index n = actions.rows();
  SAIL_THROW_UNLESS(!start_poses_.empty(), "ActionScheduler: Start() before AddChunk()");
  SAIL_THROW_UNLESS(n >= 1 && actions.cols() == kActionDimsPerArm * config_.num_arms,
                    "ActionScheduler: a chunk needs rows of "
                        << kActionDimsPerArm * config_.num_arms << " values (got " << n << " x "
                        << actions.cols() << ")");
  SAIL_THROW_UNLESS(actions.allFinite(), "ActionScheduler: chunk has non-finite actions");
  SAIL_THROW_UNLESS(static_cast<Eigen::Index>(intervals_s.size()) >= n - 1,
                    "ActionScheduler: " << n << " actions need " << n - 1 << " intervals");
  SAIL_THROW_UNLESS(critical.empty() || static_cast<Eigen::Index>(critical.size()) == n,
                    "ActionScheduler: one critical flag per action");
  SAIL_THROW_UNLESS(t_arrive_s >= t_obs_s - kTimeEps && t_arrive_s >= last_arrival_s_ - kTimeEps,
                    "ActionScheduler: chunk arrives at "
                        << t_arrive_s << " s, before its observation (" << t_obs_s
                        << " s) or the previous chunk");
  for (size_t j = 0; j + 1 < static_cast<size_t>(n); ++j)
    SAIL_THROW_UNLESS(intervals_s[j] > 0, "ActionScheduler: interval " << j << " is not positive");
  SAIL_THROW_UNLESS(first_interval_s >= 0 && std::isfinite(first_interval_s),
                    "ActionScheduler: first interval " << first_interval_s << " s is not >= 0");
  const bool end_of_interval = first_interval_s > 0;

  const std::vector<double> nominal_s = NominalTimes(t_obs_s, n, intervals_s, first_interval_s);
  const double steps_before_first = end_of_interval ? 1.0 : 0.0;
  const double obs_progress = ProgressAt(t_obs_s);
  const double shift_s = Shift(t_obs_s, t_arrive_s, nominal_s, intervals_s, first_interval_s);
  if (config_.placement == ChunkPlacement::kLatencyAware)
    stats_.held_shift_s += std::max(0.0, shift_s);

  // The target where the switch happens, so it stays continuous.
  ScheduledAction anchor;
  anchor.t_s = t_arrive_s;
  anchor.gripper_from_s = t_arrive_s;
  anchor.action = InterpolatedAction(t_arrive_s);
  anchor.chunk = -1;

  // Drop the old plan from the switch on (and its progress).
  const double anchor_progress = ProgressAt(t_arrive_s);
  while (!plan_.empty() && plan_.back().t_s >= t_arrive_s - kTimeEps) {
    if (plan_.back().chunk >= 0 && plan_.back().t_s > t_arrive_s + kTimeEps) ++stats_.old_dropped;
    plan_.pop_back();
  }
  while (!progress_.empty() && progress_.back().first >= t_arrive_s - kTimeEps)
    progress_.pop_back();
  plan_.push_back(anchor);
  progress_.emplace_back(t_arrive_s, anchor_progress);

  // Place the new actions; skip the ones at or before the switch.
  std::vector<double> times_s;
  times_s.reserve(static_cast<size_t>(n));
  for (Eigen::Index j = 0; j < n; ++j) {
    // The interval that ends at action j (before action 0: none for
    // commanded poses, first_interval_s for reached ones).
    const double interval = j > 0 ? intervals_s[static_cast<size_t>(j - 1)] : first_interval_s;
    const double t = nominal_s[static_cast<size_t>(j)] + shift_s;
    times_s.push_back(t);
    // How close after the switch an action may be: a fraction of its own
    // interval (a commanded action 0 has none: the chunk's first one).
    const double lead = interval > 0 ? interval : n > 1 ? intervals_s[0] : config_.demo_interval_s;
    if (t <= t_arrive_s + config_.min_lead_fraction * lead) {
      if (t < t_arrive_s - kTimeEps || j > 0) ++stats_.stale_skipped;
      continue;
    }
    ScheduledAction a;
    a.t_s = t;
    // A reached pose's gripper command belongs to the start of its interval
    // (never before the switch: the anchor holds what was in effect there).
    a.gripper_from_s = end_of_interval ? std::max(t - interval, t_arrive_s) : t;
    a.action = actions.row(j).transpose();
    // A degenerate rotation means no orientation: keep the preceding one.
    for (int i = 0; i < config_.num_arms; ++i) {
      double* arm = a.action.data() + kActionDimsPerArm * i;
      if (!policy::HasDegenerateRotation(arm)) continue;
      const double* before = plan_.back().action.data() + kActionDimsPerArm * i;
      std::copy(before + 3, before + 9, arm + 3);
      ++stats_.degenerate_rotations;
    }
    a.critical = !critical.empty() && critical[static_cast<size_t>(j)];
    a.chunk = stats_.chunks;
    plan_.push_back(std::move(a));
    // At-arrival chunks start from the anchor's progress.
    const double base = config_.placement == ChunkPlacement::kLatencyAware
                            ? obs_progress
                            : anchor_progress - steps_before_first;
    progress_.emplace_back(t, base + static_cast<double>(j) + steps_before_first);
  }
  while (progress_.size() > kMaxProgress) progress_.pop_front();
  ++stats_.chunks;
  last_arrival_s_ = t_arrive_s;
  if (plan_end_s() > now_s_) exhausted_ = false;
  RebuildSplines();
  return times_s;
}

void ActionScheduler::Advance(double now_s) {
  SAIL_THROW_UNLESS(now_s >= now_s_ - kTimeEps, "ActionScheduler: the clock went backwards");
  // Exhaustion: the clock is past the last planned action.
  const double end_s = plan_end_s();
  if (stats_.chunks > 0 && now_s > end_s + kTimeEps) {
    if (!exhausted_) {
      exhausted_ = true;
      ++stats_.exhaustions;
    }
    stats_.exhausted_s += now_s - std::max(now_s_, end_s);
  }
  now_s_ = std::max(now_s_, now_s);
  // Forget actions before the one preceding the current segment: the segment
  // holding now keeps both its tangents.
  size_t current = 0;
  while (current + 1 < plan_.size() && plan_[current + 1].t_s <= now_s_) ++current;
  if (current >= 2) {
    plan_.erase(plan_.begin(), plan_.begin() + static_cast<long>(current - 1));
    RebuildSplines();
  }
}

void ActionScheduler::RebuildSplines() {
  splines_.clear();
  if (plan_.empty()) return;
  for (int i = 0; i < config_.num_arms; ++i) {
    std::vector<controller::TimedPose> poses;
    poses.reserve(plan_.size());
    for (const auto& a : plan_)
      poses.push_back({a.t_s, policy::UnpackPose(a.action.data() + kActionDimsPerArm * i)});
    splines_.emplace_back(std::move(poses));
  }
}

ArmTarget ActionScheduler::Target(int arm, double t_s) const {
  SAIL_THROW_UNLESS(arm >= 0 && arm < config_.num_arms, "ActionScheduler: no arm " << arm);
  ArmTarget out;
  if (plan_.empty()) {
    SAIL_THROW_UNLESS(!start_poses_.empty(), "ActionScheduler: Start() before Target()");
    out.pose = start_poses_[static_cast<size_t>(arm)];
    out.gripper_width_m = start_widths_m_[static_cast<size_t>(arm)];
    return out;
  }
  const controller::PoseSpline& s = splines_[static_cast<size_t>(arm)];
  out.pose = s.Pose(t_s);
  out.twist = s.Twist(t_s);
  // Gripper commands hold from when they take effect on.
  size_t k = 0;
  while (k + 1 < plan_.size() && plan_[k + 1].gripper_from_s <= t_s + kTimeEps) ++k;
  out.gripper_width_m = plan_[k].action[kActionDimsPerArm * arm + kGripperIndex];
  return out;
}

Eigen::MatrixXd ActionScheduler::Upcoming(double t_s, int n) const {
  std::vector<const ScheduledAction*> real;
  for (const auto& a : plan_)
    if (a.chunk >= 0) real.push_back(&a);
  // The action nearest t_s starts the condition (the new chunk's action 0
  // belongs to its observation time).
  size_t first = 0;
  while (first < real.size() && real[first]->t_s < t_s - kTimeEps) ++first;
  if (first > 0 && (first == real.size() || t_s - real[first - 1]->t_s < real[first]->t_s - t_s))
    --first;
  const Eigen::Index rows = std::min<Eigen::Index>(
      n, static_cast<Eigen::Index>(real.size()) - static_cast<Eigen::Index>(first));
  Eigen::MatrixXd out(std::max<Eigen::Index>(rows, 0), kActionDimsPerArm * config_.num_arms);
  for (Eigen::Index r = 0; r < out.rows(); ++r)
    out.row(r) = real[first + static_cast<size_t>(r)]->action.transpose();
  return out;
}

int ActionScheduler::RemainingAfter(double t_s) const {
  int n = 0;
  for (const auto& a : plan_)
    if (a.chunk >= 0 && a.t_s > t_s + kTimeEps) ++n;
  return n;
}

bool ActionScheduler::CriticalAt(double t_s) const {
  bool critical = false;
  for (const auto& a : plan_) {
    if (a.t_s > t_s + kTimeEps) break;
    if (a.chunk >= 0) critical = a.critical;
  }
  return critical;
}

double ActionScheduler::plan_end_s() const {
  // The last real action (a switch anchor alone is no action to execute).
  for (auto it = plan_.rbegin(); it != plan_.rend(); ++it)
    if (it->chunk >= 0) return it->t_s;
  return plan_.empty() ? now_s_ : plan_.front().t_s;
}

}  // namespace sail::client
