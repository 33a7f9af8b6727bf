// SAIL's action scheduler (paper Sec. 4.4): gives every action of a predicted
// chunk an execution time, switches from the old plan to the new one when the
// new chunk arrives, and turns the plan into a continuous tool target (pose,
// twist, gripper width) per arm through a spline.
//
// Times are the robot's clock (sim time in lockstep), in seconds. A chunk is
// predicted from the observation at t_obs; its action j belongs to the time
// t_obs + sum_{k<j} delta_k, delta_k = max(c_k delta*, delta_lb)
// (IntervalsFor). The chunk arrives at t_arrive >= t_obs.
//
// What an action's time means depends on what the policy predicts. A
// commanded pose is the target sent at the start of its interval (the
// demos' command at sample r), so action j is due at the time above. A
// reached pose is where the robot was at the end of its interval (the
// demos' pose at sample r + 1), so action j is due one interval later,
// t_obs + sum_{k<=j} delta_k; its gripper command, which the demos sent at
// sample r, still takes effect at the start of that interval. AddChunk's
// first_interval_s selects the second reading.
//
// Two ways to place a chunk:
//   kLatencyAware (SAIL): actions keep their times from t_obs; the ones at or
//     before t_arrive are stale and skipped, the old plan's actions after
//     t_arrive are dropped. While inference runs the old plan keeps going.
//     The new chunk is placed by the robot's progress: its action j is j
//     (commanded) or j + 1 (reached) actions of motion past the
//     observation, and the old plan's progress between t_obs and t_arrive
//     (its actions passed, fractions of intervals included) says how far the
//     robot got. The chunk is shifted so that it has made as much progress
//     at t_arrive. When both chunks give the flight's actions the same
//     intervals this is exactly the times from t_obs; time the robot held
//     instead of moving (before the first chunk arrived, or after the plan
//     ran out, also for a request made while an earlier one was in flight)
//     shifts the chunk later, so only motion that happened is skipped; and a
//     chunk whose actions run faster (or slower) than those of the plan it
//     replaces (adaptive speed, the critical flags disagreeing) skips as
//     many actions as the robot executed, not as many as fit in the time.
//   kAtArrival (Diffusion Policy's naive deployment): the chunk starts at
//     t_arrive with action 0; the robot holds its last target while it waits.
//     A commanded action 0 is the command at the observation, which is the
//     target the robot held while it waited: the switch anchor stands in for
//     it, so the target does not jump by the two chunks' disagreement, and
//     actions 1.. give the chunk its action_steps intervals of motion.
// Either way an anchor at t_arrive (the old plan's target there) keeps the
// target continuous across the switch. When the clock passes the last action
// before a new chunk arrived the plan is exhausted: the target holds, and the
// scheduler counts the event and its duration (ScheduleStats).
// No DDS, no simulator, no policy in here.
#pragma once

#include <deque>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "sail/controller/osc.h"
#include "sail/controller/pose_spline.h"

namespace sail::client {

enum class ChunkPlacement { kLatencyAware, kAtArrival };

struct ScheduleConfig {
  int num_arms = 1;
  double demo_interval_s = 0.05;  // delta*: spacing of the demonstrations' actions
  ChunkPlacement placement = ChunkPlacement::kLatencyAware;
  // A new action closer than this fraction of its interval after t_arrive is
  // skipped too: reaching it would need a jump of the target.
  double min_lead_fraction = 0.25;
};

// One interval: max(c * delta*, delta_lb) for a speed factor c > 0.
double IntervalFor(double speed_factor, double demo_interval_s, double interval_lower_bound_s);

// delta_j = max(c_j * delta*, delta_lb) for per-action speed factors c_j (> 0).
std::vector<double> IntervalsFor(const Eigen::VectorXd& speed_factors, double demo_interval_s,
                                 double interval_lower_bound_s);

// delta_lb = delay / (H_p - H_c) (paper appendix "Derivation of Lower Bound"):
// the shortest interval at which a chunk lasts through the next inference and
// still leaves H_c actions to condition on. Precondition: H_p > H_c.
double IntervalLowerBound(double delay_s, int pred_horizon, int cond_horizon);

// When a latency-aware runtime observes next, for a chunk observed at t_obs
// with these intervals: after `action_steps` intervals (receding horizon),
// or earlier so that the next chunk, arriving `delay_s` later, lands while
// the chunk's last H_c actions are still ahead. Never sooner than
// min_period_s after t_obs. With delta >= delta_lb this keeps the plan from
// running out (requests may overlap when delay exceeds the period).
double NextObservationTime(double t_obs_s, const std::vector<double>& intervals_s, int action_steps,
                           int cond_horizon, double delay_s, double min_period_s);

struct ScheduledAction {
  double t_s = 0.0;
  double gripper_from_s = 0.0;  // when its gripper command takes effect (<= t_s)
  Eigen::VectorXd action;       // all arms, raw units (policy/action_encoding.h per arm)
  bool critical = false;
  int chunk = -1;  // index of the chunk it came from (-1: a switch anchor)
};

struct ScheduleStats {
  int chunks = 0;
  int stale_skipped = 0;  // new actions already in the past on arrival
  int old_dropped = 0;    // old actions replaced by a newer chunk
  // Actions whose 6-D rotation was degenerate (policy::HasDegenerateRotation):
  // they keep the preceding action's orientation.
  int degenerate_rotations = 0;
  int exhaustions = 0;       // times the plan ran out before the next chunk arrived
  double exhausted_s = 0.0;  // total time spent with no action ahead
  // Total shift of chunks later than their times from t_obs (latency-aware):
  // time the robot held, or progressed less than the chunk's own timing.
  double held_shift_s = 0.0;
};

struct ArmTarget {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  controller::Vector6d twist = controller::Vector6d::Zero();  // [v; w] along the spline
  double gripper_width_m = 0.0;
};

class ActionScheduler {
 public:
  explicit ActionScheduler(ScheduleConfig config);

  // Before any chunk: the target holds these poses and widths (one per arm).
  void Start(const std::vector<Eigen::Isometry3d>& poses, const std::vector<double>& widths_m);

  // Places a chunk observed at t_obs that arrives at t_arrive (>= t_obs, and
  // not before the previous arrival). actions: (n, num_arms * 10);
  // intervals_s: n - 1 or more values (IntervalsFor); critical: n flags or
  // empty. first_interval_s: 0 for commanded poses (action 0 is due when the
  // chunk starts); for reached poses the interval that ends at action 0
  // (> 0), every action then due at the end of its interval (see above).
  // Returns the time each row was given, stale ones included (what the
  // metrics compare consecutive chunks at). Throws sail::Error for
  // inconsistent shapes or times.
  std::vector<double> AddChunk(double t_obs_s, double t_arrive_s, const Eigen::MatrixXd& actions,
                               const std::vector<double>& intervals_s,
                               const std::vector<bool>& critical, double first_interval_s = 0.0);

  // The times AddChunk would give the first `rows` actions of a chunk with
  // these arguments now, stale ones included; nothing changes. Throws
  // sail::Error for fewer than rows - 1 intervals.
  std::vector<double> ChunkTimes(double t_obs_s, double t_arrive_s, int rows,
                                 const std::vector<double>& intervals_s,
                                 double first_interval_s = 0.0) const;

  // Moves the clock to now_s (non-decreasing): counts exhaustion and forgets
  // actions that can no longer matter.
  void Advance(double now_s);

  // The target of arm i at time t_s (current plan; holds past the last action).
  ArmTarget Target(int arm, double t_s) const;

  // Up to n planned actions starting with the one nearest t_s: the
  // condition for guiding the chunk observed at t_s. Fewer rows when the
  // plan ends.
  Eigen::MatrixXd Upcoming(double t_s, int n) const;
  // Planned actions strictly after t_s.
  int RemainingAfter(double t_s) const;
  // Whether the action executing at t_s (the latest at or before it) is critical.
  bool CriticalAt(double t_s) const;
  // Time of the plan's last action (not counting switch anchors).
  double plan_end_s() const;
  bool exhausted() const { return exhausted_; }

  const std::deque<ScheduledAction>& plan() const { return plan_; }
  const ScheduleStats& stats() const { return stats_; }

 private:
  static std::vector<double> NominalTimes(double t_obs_s, Eigen::Index n,
                                          const std::vector<double>& intervals_s,
                                          double first_interval_s);
  double Shift(double t_obs_s, double t_arrive_s, const std::vector<double>& nominal_s,
               const std::vector<double>& intervals_s, double first_interval_s) const;
  void RebuildSplines();
  Eigen::VectorXd InterpolatedAction(double t_s) const;
  // The robot's progress along the plans at t_s, in actions (progress_).
  double ProgressAt(double t_s) const;

  ScheduleConfig config_;
  std::deque<ScheduledAction> plan_;
  std::vector<controller::PoseSpline> splines_;  // per arm, over plan_
  std::vector<Eigen::Isometry3d> start_poses_;
  std::vector<double> start_widths_m_;
  ScheduleStats stats_;
  // (time, progress) of every switch anchor and every action placed and not
  // dropped, ascending: progress is linear between them and constant after
  // the last (the robot holds). The latest kMaxProgress are kept.
  std::deque<std::pair<double, double>> progress_;
  static constexpr size_t kMaxProgress = 16384;
  double now_s_ = 0.0;
  double last_arrival_s_ = -1e300;
  bool exhausted_ = false;
};

}  // namespace sail::client
