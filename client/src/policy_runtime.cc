#include "sail/client/policy_runtime.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <deque>
#include <future>
#include <limits>
#include <memory>

#include "sail/client/temporal_ensemble.h"
#include "sail/common/check.h"
#include "sail/policy/action_encoding.h"
#include "sail/policy/bid.h"
#include "sail/policy/waypoints.h"
#include "sail/worlds/demonstrator.h"

namespace sail::client {
namespace {

constexpr double kEps = 1e-9;

// The delay the schedule plans for before anything is measured: the
// modelled one (a delay in actions, at c_fast) and the jitter's bound.
double PlannedDelay(const PolicyRolloutOptions& o, const MethodSpec& m) {
  const double modelled_s = o.delay_actions > 0
                                ? o.delay_actions * IntervalFor(m.speed.c_fast, kDemoPeriodS, 0.0)
                                : o.inference_delay_s;
  return modelled_s + LatencyPlanningBound(o.inference_jitter);
}

// The policy's observation row: its keys, concatenated in layout order.
Eigen::VectorXd ObservationRow(const ObservationValues& keys, const policy::PolicyLayout& l) {
  Eigen::VectorXd row(l.obs_dim);
  Eigen::Index at = 0;
  for (size_t k = 0; k < l.obs_keys.size(); ++k) {
    const auto it = keys.find(l.obs_keys[k]);
    SAIL_THROW_UNLESS(it != keys.end(),
                      "policy observes '" << l.obs_keys[k] << "', which this world does not offer");
    row.segment(at, it->second.size()) = it->second;
    at += it->second.size();
  }
  return row;
}

// A request whose chunk is still on its way (modelled delay).
struct InFlight {
  double t_obs_s = 0.0, t_arrive_s = 0.0;
  Eigen::MatrixXd actions;    // gripper snapped, truncated as the method executes them
  Eigen::MatrixXd predicted;  // gripper snapped, all H_p rows (for the record)
  // Temporal ensembling: the whole prediction with its gripper widths as
  // predicted (they are snapped after the mean), and how many of the rows
  // of `actions` the method executes (the others are ensembled only).
  Eigen::MatrixXd raw;
  Eigen::Index execute_rows = 0;
  std::vector<bool> critical;
  std::vector<double> intervals_s;
  double first_interval_s = 0.0;  // reached poses: the interval ending at action 0
  double guidance = 0.0;
  // Latency-aware: the next observation is timed when this chunk is placed
  // (from where the scheduler put it), with this delay planned; < 0: it was
  // timed at the request (requests overlap by design).
  double next_obs_delay_s = -1.0;
};

// One episode: the state a method needs between control steps.
class Runner {
 public:
  Runner(RobotEpisode* ep, policy::Policy* pi, uint64_t seed, const PolicyRolloutOptions& o)
      : ep_(ep),
        pi_(pi),
        seed_(seed),
        o_(o),
        m_(o.method),
        layout_(pi->layout()),
        scheduler_(ScheduleConfig{ep->num_arms(), kDemoPeriodS, m_.placement, 0.25}) {
    const policy::PolicyConfig& c = pi->config();
    planned_delay_s_ = PlannedDelay(o, m_);
    delta_lb_s_ = m_.bound_interval
                      ? IntervalLowerBound(planned_delay_s_, c.pred_horizon, c.cond_horizon)
                      : 0.0;
    if (m_.ensemble_m >= 0) ensemble_ = std::make_unique<TemporalEnsemble>(m_.ensemble_m);
    if (!o.inference_jitter.is_zero())
      jitter_ = std::make_unique<LatencySampler>(o.inference_jitter,
                                                 seed * 1000003 + o.trial * 7919 + 17);
    // Predicted widths snap to the widths the demos commanded (older
    // checkpoints do not list them: open or closed).
    const auto& levels = layout_.gripper_levels_m;
    const bool listed = static_cast<int>(levels.size()) == ep->num_arms();
    for (int i = 0; i < ep->num_arms(); ++i) {
      open_m_.push_back(ep->gripper_open_m(i));
      const auto arm = static_cast<size_t>(i);
      gripper_levels_m_.push_back(
          listed && !levels[arm].empty() ? levels[arm] : std::vector<double>{0.0, open_m_[arm]});
    }
  }

  PolicyRolloutResult Run();

 private:
  void RecordObservation();
  void ReceiveArrived(double now);
  bool ShouldObserve(double now) const;
  void Request(double now);
  policy::PolicyOutput Predict();
  policy::BidOverlap BidOverlapAt(double now) const;
  void Finish(double now, const policy::PolicyOutput& out);
  void CollectFinished(double now);
  InFlight Prepare(double now, double arrive, const policy::PolicyOutput& out, double guidance);
  void Place(InFlight chunk);
  void Ensemble(InFlight* chunk, double previous_end_s);
  void SnapGrippers(Eigen::MatrixXd* actions) const;
  double HistoryInterval(double now) const;
  double DelayOfActions(double t_obs_s) const;
  bool ReachedPoses() const { return layout_.action_source == policy::ActionSource::kReached; }
  double FirstInterval(double interval_s) const;
  std::vector<ControlTarget> Targets(double now) const;

  RobotEpisode* ep_;
  policy::Policy* pi_;
  uint64_t seed_;
  const PolicyRolloutOptions& o_;
  const MethodSpec& m_;
  const policy::PolicyLayout& layout_;
  ActionScheduler scheduler_;
  double delta_lb_s_ = 0.0;
  double planned_delay_s_ = 0.0;  // the delay the schedule plans for
  std::unique_ptr<LatencySampler> jitter_;
  std::unique_ptr<TemporalEnsemble> ensemble_;  // method.ensemble_m >= 0
  // The request being predicted (on the worker thread when asynchronous).
  struct Pending {
    double t_obs_s = 0.0, guidance = 0.0;
    policy::PolicyInput in;
    Eigen::MatrixXd condition;
    uint64_t seed = 0;
    policy::BidOverlap overlap;  // BID: what the last chunk planned for the new one's steps
    std::chrono::steady_clock::time_point start;
  } pending_;
  std::future<policy::PolicyOutput> worker_;
  double measured_max_s_ = 0.0;
  double last_arrival_s_ = 0.0;
  std::vector<std::vector<double>> gripper_levels_m_;  // per arm, ascending
  std::vector<double> open_m_;

  std::deque<std::pair<double, Eigen::VectorXd>> history_;  // (t, observation row), ~1 s
  ObservationValues previous_;
  std::deque<InFlight> in_flight_;
  // BID: the last chunk as predicted (all H_p rows) and the time of each row.
  Eigen::MatrixXd bid_plan_;
  std::vector<double> bid_plan_times_s_;
  double next_obs_s_ = 0.0;
  uint64_t call_ = 0;
  double inference_wall_s_ = 0.0, speed_time_s_ = 0.0;
  PolicyRolloutResult result_;
};

// One observation row per control step; the policy's T_o rows are picked
// from them at the action interval in effect.
void Runner::RecordObservation() {
  ObservationValues keys = ep_->ObserveValues(previous_.empty() ? nullptr : &previous_);
  history_.emplace_back(ep_->time_s(), ObservationRow(keys, layout_));
  previous_ = std::move(keys);
  while (history_.size() > 2 && history_.front().first < ep_->time_s() - 2.0) history_.pop_front();
}

// The demos' rows were delta* apart at demo speed; at speed c they are
// c * delta* apart in the robot's time.
double Runner::HistoryInterval(double now) const {
  const bool slow = scheduler_.CriticalAt(now);
  return IntervalFor(slow ? m_.speed.c_slow : m_.speed.c_fast, kDemoPeriodS, delta_lb_s_);
}

// A reached pose is where the robot was one interval after the observation
// (ActionScheduler): the chunk's action 0 is due that much after t_obs. A
// commanded pose is due at it.
double Runner::FirstInterval(double interval_s) const { return ReachedPoses() ? interval_s : 0.0; }

// The time the robot takes for the next options.delay_actions actions of
// its plan after t_obs (past the plan's end, at the interval in effect).
double Runner::DelayOfActions(double t_obs_s) const {
  int n = 0;
  double last_s = t_obs_s;
  for (const ScheduledAction& a : scheduler_.plan()) {
    if (a.chunk < 0 || a.t_s <= t_obs_s + kEps) continue;
    last_s = a.t_s;
    if (++n == o_.delay_actions) return last_s - t_obs_s;
  }
  return last_s - t_obs_s + (o_.delay_actions - n) * HistoryInterval(last_s);
}

bool Runner::ShouldObserve(double now) const {
  if (worker_.valid()) return false;  // one inference at a time
  if (call_ == 0) return true;
  // Diffusion Policy: the next chunk when this one is used up.
  if (m_.placement == ChunkPlacement::kAtArrival)
    return in_flight_.empty() && scheduler_.stats().chunks > 0 &&
           now >= scheduler_.plan_end_s() - kEps;
  // SAIL: on its schedule, also while earlier requests are still in flight.
  return now >= next_obs_s_ - kEps;
}

// Observe, pick the guidance (EAG), predict; the chunk arrives after the delay.
void Runner::Request(double now) {
  const int to = pi_->config().obs_horizon, hc = pi_->config().cond_horizon;
  policy::PolicyInput in;
  in.obs.resize(to, layout_.obs_dim);
  const double step = HistoryInterval(now);
  for (int k = 0; k < to; ++k) {
    // The recorded row nearest now - (T_o - 1 - k) * step (the oldest when too early).
    const double t = now - (to - 1 - k) * step;
    size_t best = history_.size() - 1;
    while (best > 0 && history_[best - 1].first >= t - kEps) --best;
    if (best > 0 && t - history_[best - 1].first < history_[best].first - t) --best;
    in.obs.row(k) = history_[best].second.transpose();
  }
  // Guidance: the old plan's next H_c actions from where the new chunk's
  // action 0 falls, if the arms track their targets.
  const Eigen::MatrixXd condition = scheduler_.Upcoming(now + FirstInterval(step), hc);
  std::vector<TrackingError> errors;
  const worlds::DemoObservation seen = ep_->Observe();
  for (int i = 0; i < ep_->num_arms(); ++i)
    errors.push_back(
        PoseError(scheduler_.Target(i, now).pose, seen.arms[static_cast<size_t>(i)].tcp_pose));
  const bool have = scheduler_.stats().chunks > 0 && condition.rows() == hc;
  const double w = GuidanceWeight(m_.guidance, errors, have);

  pending_.t_obs_s = now;
  pending_.guidance = w;
  pending_.in = std::move(in);
  pending_.condition = condition;
  pending_.seed = seed_ * 1000003 + o_.trial * 7919 + call_++;
  if (m_.bid.samples >= 2) pending_.overlap = BidOverlapAt(now);
  pending_.start = std::chrono::steady_clock::now();
  if (!o_.async_inference) {
    const policy::PolicyOutput out = Predict();
    Finish(now, out);
    return;
  }
  // Real time: the control loop keeps tracking the plan meanwhile.
  worker_ = std::async(std::launch::async, [this] { return Predict(); });
}

policy::PolicyOutput Runner::Predict() {
  const Pending& p = pending_;
  const Eigen::MatrixXd* condition = p.guidance > 0 ? &p.condition : nullptr;
  if (m_.bid.samples < 2) return pi_->Predict(p.in, condition, p.guidance, p.seed);
  // BID: sample, and keep the chunk most coherent with the last plan.
  std::vector<policy::PolicyOutput> outs;
  std::vector<Eigen::MatrixXd> strong, weak;
  for (int i = 0; i < m_.bid.samples; ++i) {
    const uint64_t seed = p.seed * 131 + static_cast<uint64_t>(i);
    outs.push_back(pi_->Predict(p.in, condition, p.guidance, seed));
    strong.push_back(outs.back().actions);
    if (o_.bid_weak)
      weak.push_back(o_.bid_weak->Predict(p.in, nullptr, 0.0, seed + 0x9e3779b9ULL).actions);
  }
  return outs[policy::BidSelect(strong, weak, p.overlap, m_.bid)];
}

// BID: the rows the last chunk planned at the new chunk's step times (the
// new chunk starts when it arrives (DP) or at the observation (SAIL) and
// steps at the interval in effect now).
policy::BidOverlap Runner::BidOverlapAt(double now) const {
  policy::BidOverlap o;
  if (bid_plan_times_s_.empty()) return o;
  const int hp = pi_->config().pred_horizon;
  const double t0 = m_.placement == ChunkPlacement::kAtArrival ? now + o_.inference_delay_s : now;
  const double step = HistoryInterval(now);
  o.planned.resize(hp, bid_plan_.cols());
  for (int i = 0; i < hp; ++i) {
    const double t = t0 + i * step;
    if (t > bid_plan_times_s_.back() + kEps) break;
    // The planned row nearest t.
    const auto it = std::lower_bound(bid_plan_times_s_.begin(), bid_plan_times_s_.end(), t);
    size_t j = static_cast<size_t>(it - bid_plan_times_s_.begin());
    if (j == bid_plan_times_s_.size() || (j > 0 && t - bid_plan_times_s_[j - 1] < *it - t)) --j;
    o.planned.row(o.rows++) = bid_plan_.row(static_cast<Eigen::Index>(j));
  }
  o.planned.conservativeResize(o.rows, Eigen::NoChange);
  return o;
}

// The chunk is back (sim time `now`): count it and send it on its way to the
// scheduler.
void Runner::Finish(double now, const policy::PolicyOutput& out) {
  const Pending& p = pending_;
  const double wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - p.start).count();
  inference_wall_s_ += wall_s;
  ep_->RecordInference(wall_s);
  ++result_.inferences;
  if (p.guidance > 0) ++result_.guided_inferences;
  if (o_.on_chunk) o_.on_chunk(p.t_obs_s, p.in, out, p.guidance);
  // When the chunk arrives: the modelled delay, drawn jitter or the
  // measured time (real time: it is back now, the injected part comes on
  // top); never before an earlier chunk (chunks arrive in order).
  double delay_s = o_.delay_actions > 0 ? DelayOfActions(p.t_obs_s) : o_.inference_delay_s;
  if (jitter_) delay_s += jitter_->Next().delay_s;
  if (o_.measured_delay && !o_.async_inference) {
    delay_s += wall_s;
    // The schedule plans for the slowest inference so far: this chunk's
    // next request and intervals already (requests may overlap here, so
    // the paper's bound is for the delay itself).
    measured_max_s_ = std::max(measured_max_s_, wall_s);
    planned_delay_s_ = PlannedDelay(o_, m_) + measured_max_s_;
    if (m_.bound_interval)
      delta_lb_s_ = IntervalLowerBound(planned_delay_s_, pi_->config().pred_horizon,
                                       pi_->config().cond_horizon);
  }
  last_arrival_s_ = std::max(last_arrival_s_, (o_.async_inference ? now : p.t_obs_s) + delay_s);
  if (o_.async_inference) {
    // Plan for what inference really costs here. One inference runs at a
    // time, so the next request can only be made when this chunk is back: a
    // chunk must last two delays past its H_c conditioning actions, and the
    // paper's bound is taken for twice the delay.
    measured_max_s_ = std::max(measured_max_s_, now - p.t_obs_s);
    planned_delay_s_ = PlannedDelay(o_, m_) + measured_max_s_;
    if (m_.bound_interval)
      delta_lb_s_ = IntervalLowerBound(2 * planned_delay_s_, pi_->config().pred_horizon,
                                       pi_->config().cond_horizon);
  }
  in_flight_.push_back(Prepare(p.t_obs_s, last_arrival_s_, out, p.guidance));
}

// Real time: takes the worker's chunk once it is done.
void Runner::CollectFinished(double now) {
  if (!worker_.valid() || worker_.wait_for(std::chrono::seconds(0)) != std::future_status::ready)
    return;
  const policy::PolicyOutput out = worker_.get();
  Finish(now, out);
}

// Snaps the gripper, flags critical actions and times the chunk; decides
// when to observe next.
InFlight Runner::Prepare(double now, double arrive, const policy::PolicyOutput& out,
                         double guidance) {
  InFlight f;
  f.t_obs_s = now;
  f.t_arrive_s = arrive;
  f.guidance = guidance;
  f.actions = out.actions;
  // Delta poses (Aggregated Actions): each arm moves on from the target in
  // effect when it was observed.
  if (layout_.action_source == policy::ActionSource::kAggregated) {
    Eigen::VectorXd start(3 * ep_->num_arms());
    for (int i = 0; i < ep_->num_arms(); ++i)
      start.segment<3>(3 * i) = scheduler_.Target(i, now).pose.translation();
    f.actions = policy::AccumulateAggregatedActions(out.actions, start);
  }
  if (ensemble_) f.raw = f.actions;
  SnapGrippers(&f.actions);
  if (o_.record) f.predicted = f.actions;
  // DP executes the first action_steps intervals of a chunk, then waits
  // (commanded: action 0 is the target at the arrival, so one more row).
  // Temporal ensembling keeps every row to the placement (Ensemble).
  f.execute_rows = f.actions.rows();
  if (m_.placement == ChunkPlacement::kAtArrival)
    f.execute_rows =
        std::min<Eigen::Index>(f.actions.rows(), m_.action_steps + (ReachedPoses() ? 0 : 1));
  if (!ensemble_) f.actions.conservativeResize(f.execute_rows, Eigen::NoChange);
  const Eigen::Index n = f.actions.rows();
  const Eigen::VectorXd p =
      out.critical.size() >= n ? Eigen::VectorXd(out.critical.head(n)) : Eigen::VectorXd();
  f.critical = CriticalFlags(m_.speed.source, f.actions, p, open_m_);
  const Eigen::VectorXd speeds = SpeedFactors(m_.speed, f.critical);
  f.intervals_s = IntervalsFor(speeds, kDemoPeriodS, delta_lb_s_);
  // The interval ending at action 0 takes action 0's speed (IntervalsFor's rule).
  f.first_interval_s = FirstInterval(IntervalFor(speeds[0], kDemoPeriodS, delta_lb_s_));
  // No interval asks a target to outrun the arm's speed bounds.
  if (m_.speed.max_tool_speed_m_s > 0 || m_.speed.max_tool_angular_speed_rad_s > 0) {
    std::vector<Eigen::Isometry3d> start;
    for (int i = 0; i < ep_->num_arms(); ++i) start.push_back(scheduler_.Target(i, now).pose);
    result_.speed_bounded_intervals +=
        BoundIntervalsByToolSpeed(m_.speed, f.actions, start, &f.intervals_s, &f.first_interval_s);
  }
  // BID: remember the whole prediction and when each row falls.
  if (m_.bid.samples >= 2) {
    bid_plan_ = out.actions;
    bid_plan_times_s_.assign(1, m_.placement == ChunkPlacement::kAtArrival ? arrive : now);
    for (Eigen::Index j = 1; j < bid_plan_.rows(); ++j)
      bid_plan_times_s_.push_back(
          bid_plan_times_s_.back() +
          (f.intervals_s.empty()
               ? HistoryInterval(now)
               : f.intervals_s[std::min(static_cast<size_t>(j - 1), f.intervals_s.size() - 1)]));
  }
  // SAIL observes again after action_steps intervals, or earlier so that the
  // next chunk arrives while H_c actions of this one remain. A delay in
  // actions lasts as long as this chunk's next ones.
  double plan_delay_s = planned_delay_s_;
  if (o_.delay_actions > 0) {
    plan_delay_s -= o_.delay_actions * IntervalFor(m_.speed.c_fast, kDemoPeriodS, 0.0);
    for (int k = 0; k < o_.delay_actions; ++k)
      plan_delay_s += f.intervals_s[std::min<size_t>(static_cast<size_t>(m_.action_steps + k),
                                                     f.intervals_s.size() - 1)];
  }
  next_obs_s_ = NextObservationTime(now, f.intervals_s, m_.action_steps, pi_->config().cond_horizon,
                                    plan_delay_s, ep_->control_dt_s());
  // When the next request is planned after this chunk lands, it is timed
  // from where the scheduler puts the chunk: a chunk shifted for time the
  // robot held, or for actions that ran at other intervals than its own,
  // would otherwise be observed again too early (requests piling up behind
  // a delay longer than planned) or too late.
  if (m_.placement == ChunkPlacement::kLatencyAware && next_obs_s_ >= now + plan_delay_s) {
    f.next_obs_delay_s = plan_delay_s;
    next_obs_s_ = std::numeric_limits<double>::infinity();
  }
  return f;
}

// Predicted widths snap to the gripper levels (options.discrete_gripper).
void Runner::SnapGrippers(Eigen::MatrixXd* actions) const {
  if (!o_.discrete_gripper) return;
  for (int i = 0; i < ep_->num_arms(); ++i) {
    const Eigen::Index col = policy::kActionDimsPerArm * i + policy::kGripperIndex;
    const std::vector<double>& levels = gripper_levels_m_[static_cast<size_t>(i)];
    for (Eigen::Index j = 0; j < actions->rows(); ++j)
      (*actions)(j, col) = policy::NearestGripperLevel((*actions)(j, col), levels);
  }
}

// Temporal ensembling: the chunk joins the ensemble at the times the
// scheduler is about to give its rows, and the rows executed become the
// ensemble's means at those times, gripper widths snapped after the mean.
void Runner::Ensemble(InFlight* f, double previous_end_s) {
  const auto rows = static_cast<int>(f->raw.rows());
  const std::vector<double> times =
      scheduler_.ChunkTimes(f->t_obs_s, f->t_arrive_s, rows, f->intervals_s, f->first_interval_s);
  // The robot held from the plan's end until this arrival: what the older
  // chunks predict past that end is for motion that comes that much later.
  if (scheduler_.stats().chunks > 0 && previous_end_s < f->t_arrive_s - kEps)
    ensemble_->Delay(previous_end_s, f->t_arrive_s - previous_end_s);
  ensemble_->DropEndedBefore(f->t_arrive_s);
  ensemble_->Add({f->raw, times});
  const Eigen::Index keep = f->execute_rows;
  Eigen::VectorXd mean;
  for (Eigen::Index j = 0; j < keep; ++j) {
    ensemble_->At(times[static_cast<size_t>(j)], &mean);  // the new chunk covers its own times
    f->actions.row(j) = mean.transpose();
  }
  f->actions.conservativeResize(keep, Eigen::NoChange);
  SnapGrippers(&f->actions);
  f->critical.resize(static_cast<size_t>(keep));
}

// Hands an arrived chunk to the scheduler.
void Runner::Place(InFlight f) {
  const bool first = scheduler_.stats().chunks == 0;
  const double previous_end_s = scheduler_.plan_end_s();
  if (ensemble_) Ensemble(&f, previous_end_s);
  const std::vector<double> times = scheduler_.AddChunk(
      f.t_obs_s, f.t_arrive_s, f.actions, f.intervals_s, f.critical, f.first_interval_s);
  // Guidance constrains the chunk's first H_c actions. When even the one
  // after them was due before the chunk arrived, the executed actions
  // follow unguided ones (the delay spans more than H_c intervals).
  const size_t hc = static_cast<size_t>(pi_->config().cond_horizon);
  if (f.guidance > 0 && hc < times.size() && times[hc] < f.t_arrive_s - kEps)
    ++result_.stale_guided_inferences;
  if (f.next_obs_delay_s >= 0) {
    // The chunk's observation time as placed (its action 0 is due
    // first_interval_s after it).
    const double placed_obs_s = times.front() - f.first_interval_s;
    next_obs_s_ =
        NextObservationTime(placed_obs_s, f.intervals_s, m_.action_steps,
                            pi_->config().cond_horizon, f.next_obs_delay_s, ep_->control_dt_s());
  }
  if (!o_.record) return;
  // The robot held from the previous plan's end until this arrival (DP
  // waits out every inference; SAIL after an exhaustion): what the previous
  // chunk planned past its executed part comes that much later, so CON and
  // WED compare the two chunks at the same point of the motion.
  if (!first && !result_.chunks.empty() && previous_end_s < f.t_arrive_s - kEps)
    for (double& t : result_.chunks.back().times_s)
      if (t > previous_end_s + kEps) t += f.t_arrive_s - previous_end_s;
  ChunkRecord r;
  r.t_obs_s = f.t_obs_s;
  r.t_arrive_s = f.t_arrive_s;
  // The whole prediction, the actions past what DP executes at its last
  // interval too: consecutive chunks then overlap in time for CON and WED.
  // Each row at the time the scheduler gave it (held time included), the
  // rows it was not given one interval apart after them.
  r.actions = f.predicted;
  r.guidance = f.guidance;
  r.times_s = times;
  const double step_s = f.intervals_s.empty() ? HistoryInterval(f.t_obs_s) : f.intervals_s.back();
  while (static_cast<Eigen::Index>(r.times_s.size()) < f.predicted.rows())
    r.times_s.push_back(r.times_s.back() + step_s);
  result_.chunks.push_back(std::move(r));
}

void Runner::ReceiveArrived(double now) {
  while (!in_flight_.empty() && in_flight_.front().t_arrive_s <= now + kEps) {
    Place(in_flight_.front());
    in_flight_.pop_front();
  }
}

std::vector<ControlTarget> Runner::Targets(double now) const {
  std::vector<ControlTarget> targets(static_cast<size_t>(ep_->num_arms()));
  for (int i = 0; i < ep_->num_arms(); ++i) {
    const ArmTarget a = scheduler_.Target(i, now);
    ControlTarget& t = targets[static_cast<size_t>(i)];
    t.pose = a.pose;
    if (m_.feed_forward) t.twist = a.twist;
    t.gripper.width_m = a.gripper_width_m;
    t.gripper.speed_m_s = worlds::ArmCommand{}.gripper_speed_m_s;  // as the demos drove it
  }
  return targets;
}

PolicyRolloutResult Runner::Run() {
  const worlds::DemoObservation start = ep_->Observe();
  std::vector<Eigen::Isometry3d> poses;
  std::vector<double> widths;
  for (const auto& arm : start.arms) {
    poses.push_back(arm.tcp_pose);
    widths.push_back(arm.gripper_width_m);
  }
  scheduler_.Start(poses, widths);
  while (!ep_->done()) {
    const double now = ep_->time_s();
    // Sense, receive what has arrived, maybe ask for the next chunk.
    RecordObservation();
    CollectFinished(now);
    ReceiveArrived(now);
    if (ShouldObserve(now)) {
      Request(now);
      ReceiveArrived(now);  // zero delay: at once
    }
    scheduler_.Advance(now);
    speed_time_s_ += HistoryInterval(now) / kDemoPeriodS * ep_->control_dt_s();
    if (o_.record) {
      const worlds::DemoObservation seen = ep_->Observe();
      Eigen::VectorXd p(3 * ep_->num_arms());
      for (int i = 0; i < ep_->num_arms(); ++i)
        p.segment<3>(3 * i) = seen.arms[static_cast<size_t>(i)].tcp_pose.translation();
      result_.t_s.push_back(now);
      result_.tool_positions_m.push_back(std::move(p));
    }
    if (o_.on_step) o_.on_step();
    // Track the plan for one control period.
    ep_->Step(Targets(now));
  }
  if (worker_.valid()) worker_.wait();  // the policy must not outlive its use
  result_.success = ep_->success();
  result_.time_s = ep_->time_s();
  result_.mean_inference_s = result_.inferences ? inference_wall_s_ / result_.inferences : 0.0;
  result_.mean_speed_factor = result_.time_s > 0 ? speed_time_s_ / result_.time_s : 1.0;
  result_.schedule = scheduler_.stats();
  for (double e : ep_->max_tracking_error_m())
    result_.max_tracking_error_m = std::max(result_.max_tracking_error_m, e);
  return result_;
}

// Guidance conditions a chunk's first H_c actions on what the old plan holds
// there (the paper's H_c actions executed during the delay). When the delay
// spans more than H_c intervals, they are all past on arrival and the
// executed actions follow unguided ones: refused, saying what would do.
void CheckGuidanceReachesExecution(const MethodSpec& m, const policy::PolicyConfig& c,
                                   double planned_delay_s) {
  if (m.guidance.weight <= 0 || m.placement != ChunkPlacement::kLatencyAware) return;
  const double lb_s =
      m.bound_interval ? IntervalLowerBound(planned_delay_s, c.pred_horizon, c.cond_horizon) : 0.0;
  const double c_min = std::min(m.speed.c_fast, m.speed.c_slow);
  const double fastest_s = IntervalFor(c_min, kDemoPeriodS, lb_s);
  const double spans = planned_delay_s / fastest_s;
  SAIL_THROW_UNLESS(
      spans <= c.cond_horizon + 1e-6,
      "method '" << m.name << "': the planned delay of " << planned_delay_s * 1e3 << " ms spans "
                 << spans << " action intervals of " << fastest_s * 1e3 << " ms (c " << c_min
                 << "), more than the H_c = " << c.cond_horizon
                 << " actions guidance conditions on: every guided action would arrive stale "
                    "and the executed ones would be unguided. Use a delay of at most "
                 << c.cond_horizon * fastest_s * 1e3 << " ms at this speed (the paper's "
                 << "protocol delays " << c.cond_horizon << " intervals: --protocol paper), c >= "
                 << planned_delay_s / (c.cond_horizon * kDemoPeriodS)
                 << ", a policy trained with cond_horizon >= " << std::ceil(spans - 1e-6)
                 << ", or a method without guidance (guidance weight 0, e.g. sail_no_c)");
}

}  // namespace

void CheckRolloutOptions(const MethodSpec& m, const policy::PolicyConfig& c,
                         const PolicyRolloutOptions& o) {
  SAIL_THROW_UNLESS(o.delay_actions >= 0 && o.delay_actions < c.pred_horizon,
                    "policy rollout: a delay of " << o.delay_actions << " actions must be in [0, "
                                                  << c.pred_horizon << ") (H_p)");
  CheckGuidanceReachesExecution(m, c, PlannedDelay(o, m));
}

policy::PolicyLayout LayoutFromValues(const ObservationValues& keys, const std::string& world,
                                      int num_arms, const policy::PolicyConfig& config,
                                      const std::string& task) {
  policy::PolicyLayout l;
  l.task = task;
  l.world = world;
  l.obs_keys = config.obs_keys;
  for (const auto& k : config.obs_keys) {
    const auto it = keys.find(k);
    SAIL_THROW_UNLESS(it != keys.end(), "world '" << world << "' has no observation '" << k << "'");
    l.obs_key_dims.push_back(static_cast<int>(it->second.size()));
    l.obs_dim += static_cast<int>(it->second.size());
  }
  l.action_dim = policy::kActionDimsPerArm * num_arms;
  l.cameras = config.cameras;
  l.action_source = config.action_source;
  return l;
}

policy::PolicyLayout EpisodeLayout(const RobotEpisode& episode, const policy::PolicyConfig& config,
                                   const std::string& task) {
  return LayoutFromValues(episode.ObserveValues(nullptr), episode.world_name(), episode.num_arms(),
                          config, task);
}

PolicyRolloutResult RunPolicyEpisode(RobotEpisode* ep, policy::Policy* pi, uint64_t seed,
                                     const PolicyRolloutOptions& o) {
  const MethodSpec& m = o.method;
  SAIL_THROW_UNLESS(
      m.action_steps >= 1 && o.inference_delay_s >= 0 && std::isfinite(o.inference_delay_s),
      "policy rollout: action steps must be >= 1 and the delay >= 0");
  ValidateLatencySpec(o.inference_jitter, "inference");
  SAIL_THROW_UNLESS(
      o.inference_jitter.drop_probability == 0 && o.inference_jitter.burst_probability == 0,
      "policy rollout: the inference delay cannot drop chunks (drop/burst given)");
  SAIL_THROW_UNLESS(pi->layout().cameras.empty(),
                    "policy rollout in-process runs low-dimensional policies (cameras need the "
                    "renderer; use the DDS runtime)");
  SAIL_THROW_UNLESS(!o.check_action_source || pi->config().action_source == m.action_source,
                    "method '" << m.name << "' runs a policy trained on "
                               << EnumName(m.action_source) << " poses, this one was trained on "
                               << EnumName(pi->config().action_source) << " poses");
  SAIL_THROW_UNLESS(!o.check_action_source || pi->config().backbone == m.backbone,
                    "method '" << m.name << "' runs a policy with the " << EnumName(m.backbone)
                               << " backbone, this one has the " << EnumName(pi->config().backbone)
                               << " backbone (backbone: in "
                               << "its training config)");
  SAIL_THROW_UNLESS(
      m.bid.samples < 2 ||
          (m.bid.samples <= 64 && m.action_source != policy::ActionSource::kAggregated),
      "method '" << m.name << "': BID compares absolute poses with 2-64 samples, got "
                 << m.bid.samples << " samples of " << EnumName(m.action_source) << " actions");
  if (o.bid_weak) policy::CheckLayoutMatches(o.bid_weak->layout(), pi->layout());
  CheckRolloutOptions(m, pi->config(), o);
  SAIL_THROW_UNLESS(!o.async_inference || !ep->in_process(),
                    "policy rollout: asynchronous inference is for a real-time robot (a served "
                    "world with a real-time clock); in process the world waits for the policy");
  ep->Reset(seed);
  ep->set_gains(m.gains.Gains());
  policy::CheckLayoutMatches(pi->layout(), EpisodeLayout(*ep, pi->config(), pi->layout().task));
  Runner runner(ep, pi, seed, o);
  return runner.Run();
}

}  // namespace sail::client
