// The SAIL runtime without a robot: action scheduling on synthetic clocks,
// the error-adaptive guidance gate, speed modulation and the methods.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "sail/client/action_scheduler.h"
#include "sail/client/control_target.h"
#include "sail/client/guidance.h"
#include "sail/client/method.h"
#include "sail/client/speed_modulation.h"
#include "sail/common/check.h"
#include "sail/policy/action_encoding.h"

namespace sail::client {
namespace {

constexpr double kDelta = 0.05;

// A chunk of n actions moving along +x from x0 by dx per action, gripper open
// (0.08) or, from index close_at on, closed.
Eigen::MatrixXd LineChunk(int n, double x0, double dx, int close_at = 1 << 20) {
  Eigen::MatrixXd a(n, policy::kActionDimsPerArm);
  for (int j = 0; j < n; ++j) {
    Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
    p.translation() = Eigen::Vector3d(x0 + dx * j, 0.0, 0.3);
    Eigen::Matrix<double, 1, policy::kActionDimsPerArm> row;  // (MatrixXd rows are strided)
    policy::PackAction(p, j >= close_at ? 0.0 : 0.08, row.data());
    a.row(j) = row;
  }
  return a;
}

ActionScheduler Started(ChunkPlacement placement) {
  ActionScheduler s({1, kDelta, placement, 0.25});
  Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
  p.translation() = Eigen::Vector3d(0.0, 0.0, 0.3);
  s.Start({p}, {0.08});
  return s;
}

TEST(Intervals, FollowTheSpeedFactorsAndTheLowerBound) {
  Eigen::VectorXd c(4);
  c << 1.0, 0.5, 1.0, 0.25;
  const std::vector<double> d = IntervalsFor(c, kDelta, 0.0);
  ASSERT_EQ(d.size(), 3u);
  EXPECT_DOUBLE_EQ(d[0], 0.025);
  EXPECT_DOUBLE_EQ(d[1], 0.05);
  EXPECT_DOUBLE_EQ(d[2], 0.0125);
  // delta_lb = delay / (H_p - H_c): 120 ms over 16 - 4 actions.
  const double lb = IntervalLowerBound(0.12, 16, 4);
  EXPECT_DOUBLE_EQ(lb, 0.01);
  EXPECT_DOUBLE_EQ(IntervalsFor(c, kDelta, 0.02)[2], 0.02);
  EXPECT_THROW(IntervalLowerBound(0.1, 4, 4), Error);
  c[2] = 0.0;
  EXPECT_THROW(IntervalsFor(c, kDelta, 0.0), Error);
}

TEST(Scheduler, GivesEveryActionItsTimeFromTheObservation) {
  ActionScheduler s = Started(ChunkPlacement::kLatencyAware);
  Eigen::VectorXd c(6);
  c << 1, 1, 0.5, 0.5, 1, 1;
  s.AddChunk(1.0, 1.0, LineChunk(6, 0.0, 0.01), IntervalsFor(c, kDelta, 0.0), {});
  // Anchor at 1.0, action 0 (at the switch) skipped, then 1.05, 1.075, 1.1, 1.15, 1.2.
  const std::vector<double> expected{1.0, 1.05, 1.075, 1.1, 1.15, 1.2};
  ASSERT_EQ(s.plan().size(), expected.size());
  for (size_t k = 0; k < expected.size(); ++k) EXPECT_NEAR(s.plan()[k].t_s, expected[k], 1e-12);
  EXPECT_EQ(s.plan()[0].chunk, -1);
  // The target passes through every action at its time.
  for (size_t k = 1; k < expected.size(); ++k)
    EXPECT_NEAR(s.Target(0, expected[k]).pose.translation().x(), 0.01 * static_cast<double>(k),
                1e-9);
  EXPECT_EQ(s.RemainingAfter(1.1), 2);
}

// A reached pose is where the robot was one interval after the sample it
// was predicted from: it is due at the end of its interval, and its gripper
// command (sent at that sample) from the start of it. With a commanded-pose
// timing the same chunk would ask the target to jump one action ahead at
// every switch (action 0 due at the observation, skipped there).
TEST(Scheduler, AReachedPoseIsDueAtTheEndOfItsInterval) {
  ActionScheduler s = Started(ChunkPlacement::kLatencyAware);
  // x = 0.01, 0.02, 0.03, 0.04 from the start pose at x = 0; closes at action 2.
  s.AddChunk(1.0, 1.0, LineChunk(4, 0.01, 0.01, 2), std::vector<double>(3, kDelta), {}, kDelta);
  const std::vector<double> expected{1.0, 1.05, 1.1, 1.15, 1.2};
  ASSERT_EQ(s.plan().size(), expected.size());
  for (size_t k = 0; k < expected.size(); ++k) EXPECT_NEAR(s.plan()[k].t_s, expected[k], 1e-12);
  EXPECT_EQ(s.stats().stale_skipped, 0);
  // One action per interval from the start pose, no jump.
  for (size_t k = 1; k < expected.size(); ++k)
    EXPECT_NEAR(s.Target(0, expected[k]).pose.translation().x(), 0.01 * static_cast<double>(k),
                1e-9);
  // Action 2 (due at 1.15) closes the gripper from 1.10 on.
  EXPECT_DOUBLE_EQ(s.Target(0, 1.09).gripper_width_m, 0.08);
  EXPECT_DOUBLE_EQ(s.Target(0, 1.11).gripper_width_m, 0.0);
  // The condition for a chunk observed at 1.1 starts at its action 0 (1.15).
  EXPECT_NEAR(s.Upcoming(1.15, 2)(0, 0), 0.03, 1e-12);

  // 100 ms late: actions up to the arrival are stale; a kept action's
  // gripper takes effect no earlier than the switch.
  ActionScheduler late = Started(ChunkPlacement::kLatencyAware);
  late.AddChunk(1.0, 1.0, LineChunk(2, 0.0, 0.0), {kDelta}, {}, kDelta);
  late.AddChunk(1.1, 1.2, LineChunk(4, 0.01, 0.01, 2), std::vector<double>(3, kDelta), {}, kDelta);
  ASSERT_EQ(late.plan().back().chunk, 1);
  for (const ScheduledAction& a : late.plan()) {
    if (a.chunk != 1) continue;
    EXPECT_GE(a.gripper_from_s, 1.2 - 1e-12);
    EXPECT_LE(a.gripper_from_s, a.t_s + 1e-12);
  }
  EXPECT_THROW(late.AddChunk(1.3, 1.3, LineChunk(2, 0.0, 0.0), {kDelta}, {}, -kDelta), Error);
}

// A predicted 6-D rotation whose columns have shrunk means no orientation
// (Gram-Schmidt would make an arbitrary one of it): the action keeps the
// preceding action's orientation and its own position.
TEST(Scheduler, ADegenerateRotationKeepsThePrecedingOrientation) {
  ActionScheduler s = Started(ChunkPlacement::kLatencyAware);
  Eigen::MatrixXd chunk = LineChunk(4, 0.0, 0.01);
  // Action 2: first column shrunk to norm 0.09 and turned (as seen on Cups).
  chunk(2, 3) = 0.02, chunk(2, 4) = 0.09, chunk(2, 5) = -0.01;
  chunk(2, 6) = 0.52, chunk(2, 7) = -0.49, chunk(2, 8) = 0.01;
  s.AddChunk(1.0, 1.0, chunk, std::vector<double>(3, kDelta), {});
  EXPECT_EQ(s.stats().degenerate_rotations, 1);
  const ArmTarget at2 = s.Target(0, 1.1);
  EXPECT_LT((at2.pose.linear() - Eigen::Matrix3d::Identity()).norm(), 1e-9);
  EXPECT_NEAR(at2.pose.translation().x(), 0.02, 1e-9);
  // Unit columns at any orientation are kept as they are.
  EXPECT_FALSE(policy::HasDegenerateRotation(LineChunk(1, 0.0, 0.0).row(0).eval().data()));
  Eigen::Matrix<double, 1, policy::kActionDimsPerArm> turned;
  Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
  p.linear() = Eigen::AngleAxisd(2.0, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  policy::PackAction(p, 0.08, turned.data());
  EXPECT_FALSE(policy::HasDegenerateRotation(turned.data()));
  turned(6) = turned(3), turned(7) = turned(4), turned(8) = turned(5);  // parallel columns
  EXPECT_TRUE(policy::HasDegenerateRotation(turned.data()));
  turned(3) = std::numeric_limits<double>::infinity();  // not finite
  EXPECT_TRUE(policy::HasDegenerateRotation(turned.data()));
}

TEST(Scheduler, DiscardsStaleActionsAndSwitchesContinuously) {
  ActionScheduler s = Started(ChunkPlacement::kLatencyAware);
  const std::vector<double> d(15, kDelta);
  s.AddChunk(0.0, 0.0, LineChunk(16, 0.0, 0.01), d, {});
  // The second chunk, observed at 0.2 s, arrives 0.1 s later from a
  // different line (as if the policy changed its mind).
  const double t_switch = 0.3;
  s.Advance(t_switch - 1e-4);
  const Eigen::Vector3d before = s.Target(0, t_switch).pose.translation();
  s.AddChunk(0.2, t_switch, LineChunk(16, 0.03, 0.012), d, {});
  s.Advance(t_switch);
  const Eigen::Vector3d after = s.Target(0, t_switch).pose.translation();
  EXPECT_LT((after - before).norm(), 1e-9);  // continuous at the switch
  // Old actions after 0.3 s dropped (0.35 .. 0.75: 9), new ones at or
  // before 0.3 s + a quarter interval skipped (0.2, 0.25, 0.3: 3).
  EXPECT_EQ(s.stats().old_dropped, 9);
  EXPECT_EQ(s.stats().stale_skipped, 3);
  EXPECT_EQ(s.stats().held_shift_s, 0.0);  // the first chunk arrived at once
  for (const ScheduledAction& a : s.plan())
    if (a.t_s > t_switch) {
      EXPECT_EQ(a.chunk, 1);
    }
  // Shortly after, the target follows the new line.
  EXPECT_NEAR(s.Target(0, 0.35).pose.translation().x(), 0.03 + 0.012 * 3, 1e-9);
  // A chunk arriving before its observation or the previous arrival is refused.
  EXPECT_THROW(s.AddChunk(0.5, 0.4, LineChunk(16, 0, 0), d, {}), Error);
  EXPECT_THROW(s.AddChunk(0.1, 0.2, LineChunk(16, 0, 0), d, {}), Error);
}

TEST(Scheduler, TimeSpentHoldingShiftsTheChunkInsteadOfSkippingIt) {
  // The first chunk, observed at 0 and arriving 0.1 s later: the robot held
  // still meanwhile, so the chunk starts at its arrival and the target moves
  // one action per interval, not four actions in the first interval.
  ActionScheduler s = Started(ChunkPlacement::kLatencyAware);
  const double d = 0.025;
  s.AddChunk(0.0, 0.1, LineChunk(16, 0.0, 0.01), std::vector<double>(15, d), {});
  EXPECT_NEAR(s.stats().held_shift_s, 0.1, 1e-12);
  EXPECT_EQ(s.stats().stale_skipped, 0);
  EXPECT_NEAR(s.Target(0, 0.1 + d).pose.translation().x(), 0.01, 1e-9);
  EXPECT_NEAR(s.Target(0, 0.1 + 15 * d).pose.translation().x(), 0.15, 1e-9);
  // A chunk observed at 0.3 s, arriving at 0.55 s, after the plan ended at
  // 0.475 s: shifted by the 75 ms held, so only the 175 ms of motion after
  // the observation are stale (actions 0..6, and action 7 at the switch).
  s.Advance(0.55);
  EXPECT_EQ(s.stats().exhaustions, 1);
  s.AddChunk(0.3, 0.55, LineChunk(16, 0.5, 0.01), std::vector<double>(15, d), {});
  EXPECT_NEAR(s.stats().held_shift_s, 0.1 + 0.075, 1e-9);
  EXPECT_EQ(s.stats().stale_skipped, 8);
  EXPECT_NEAR(s.Target(0, 0.55 + 2 * d).pose.translation().x(), 0.5 + 0.09, 1e-9);
  // While the plan covers the flight there is no shift.
  s.Advance(0.6);
  s.AddChunk(0.6, 0.65, LineChunk(16, 0.6, 0.01), std::vector<double>(15, d), {});
  EXPECT_NEAR(s.stats().held_shift_s, 0.175, 1e-9);
}

// Temporal ensembling needs a chunk's times before the chunk is placed:
// ChunkTimes gives what AddChunk then gives, held shifts included, and
// changes nothing.
TEST(Scheduler, ChunkTimesForetellTheTimesAddChunkGives) {
  for (ChunkPlacement placement : {ChunkPlacement::kLatencyAware, ChunkPlacement::kAtArrival}) {
    ActionScheduler s = Started(placement);
    const double d = 0.025;
    const std::vector<double> intervals(15, d);
    const std::vector<double> first = s.ChunkTimes(0.0, 0.1, 16, intervals);
    EXPECT_EQ(s.stats().chunks, 0);
    EXPECT_EQ(first, s.AddChunk(0.0, 0.1, LineChunk(16, 0.0, 0.01), intervals, {}));
    s.Advance(0.55);  // past the plan's end at 0.475 s: the robot holds
    for (double first_interval_s : {0.0, d}) {
      const std::vector<double> told = s.ChunkTimes(0.3, 0.55, 16, intervals, first_interval_s);
      ActionScheduler copy = s;
      EXPECT_EQ(told, copy.AddChunk(0.3, 0.55, LineChunk(16, 0.5, 0.01), intervals, {},
                                    first_interval_s));
    }
    EXPECT_NEAR(s.ChunkTimes(0.3, 0.55, 16, intervals)[0],
                placement == ChunkPlacement::kLatencyAware ? 0.375 : 0.55, 1e-9)
        << "latency-aware: shifted by the 75 ms held; at arrival: action 0 at the arrival";
    EXPECT_THROW(s.ChunkTimes(0.3, 0.55, 16, std::vector<double>(3, d)), Error);
  }
}

// A second request made before the first chunk arrived (the delay exceeds
// the time to the next observation) was observed during the start-up hold:
// of its flight, only the time after the first arrival was motion.
TEST(Scheduler, ARequestMadeDuringTheStartUpHoldIsShiftedByThatHoldToo) {
  ActionScheduler s = Started(ChunkPlacement::kLatencyAware);
  const double d = 0.025;
  // Observed at 0, arrives at 0.2: the robot held all that time.
  const std::vector<double> first =
      s.AddChunk(0.0, 0.2, LineChunk(16, 0.0, 0.01), std::vector<double>(15, d), {});
  ASSERT_EQ(first.size(), 16u);
  EXPECT_NEAR(first[0], 0.2, 1e-12);  // every row at its shifted time
  EXPECT_NEAR(first[15], 0.2 + 15 * d, 1e-12);
  // Observed at 0.1 (the arm still at the start), arrives at 0.3: 0.1 s of
  // its flight was held, 0.1 s was motion (4 actions).
  s.Advance(0.3);
  const std::vector<double> second =
      s.AddChunk(0.1, 0.3, LineChunk(16, 0.0, 0.01), std::vector<double>(15, d), {});
  EXPECT_NEAR(second[0], 0.2, 1e-12);
  EXPECT_NEAR(s.stats().held_shift_s, 0.3, 1e-12);
  EXPECT_EQ(s.stats().stale_skipped, 5);  // 0.2 .. 0.3, not 0.1 .. 0.3 (9)
  // Both chunks follow one line, so the target moves on one action per
  // interval instead of jumping ahead.
  EXPECT_NEAR(s.Target(0, 0.3).pose.translation().x(), 0.04, 1e-9);
  EXPECT_NEAR(s.Target(0, 0.3 + d).pose.translation().x(), 0.05, 1e-9);
}

// With adaptive speed two chunks may disagree about how fast the actions
// executed during the flight run (their critical flags differ). The new
// chunk skips as many actions as the robot executed, not as many as fit in
// the time: faster, it would skip ahead of the robot (or run out entirely);
// slower, it would repeat actions already done, moving the arm backwards.
TEST(Scheduler, AChunkAtAnotherSpeedContinuesFromTheRobotsProgress) {
  // Reached poses on one line, 1 cm per action of progress.
  {
    ActionScheduler s = Started(ChunkPlacement::kLatencyAware);
    // 50 ms per action; observed and arriving at 0: progress 1 at 0.05 ...
    s.AddChunk(0.0, 0.0, LineChunk(16, 0.01, 0.01), std::vector<double>(15, 0.05), {}, 0.05);
    s.Advance(0.3);
    // Observed at 0.2 (progress 4), arrives at 0.3 (progress 6), predicting
    // 10 ms per action: actions 0 and 1 (progress 5 and 6) are past, action
    // 2 (progress 7) is due one of its intervals after the arrival.
    const std::vector<double> t =
        s.AddChunk(0.2, 0.3, LineChunk(16, 0.05, 0.01), std::vector<double>(15, 0.01), {}, 0.01);
    EXPECT_EQ(s.stats().stale_skipped, 2);
    EXPECT_NEAR(t[2], 0.31, 1e-12);
    EXPECT_NEAR(s.Target(0, 0.3).pose.translation().x(), 0.06, 1e-9);
    EXPECT_NEAR(s.Target(0, 0.31).pose.translation().x(), 0.07, 1e-9);
    EXPECT_NEAR(s.Target(0, 0.44).pose.translation().x(), 0.2, 1e-9);  // to the chunk's end
    EXPECT_GT(s.plan_end_s(), 0.43);
  }
  {
    ActionScheduler s = Started(ChunkPlacement::kLatencyAware);
    // 10 ms per action: progress 5 at 0.05, 9 at 0.09.
    s.AddChunk(0.0, 0.0, LineChunk(16, 0.01, 0.01), std::vector<double>(15, 0.01), {}, 0.01);
    s.Advance(0.09);
    // Observed at 0.05, arrives at 0.09, predicting 50 ms per action: the
    // robot already did 4 of them (progress 6..9), so action 4 comes next.
    const std::vector<double> t =
        s.AddChunk(0.05, 0.09, LineChunk(16, 0.06, 0.01), std::vector<double>(15, 0.05), {}, 0.05);
    EXPECT_EQ(s.stats().stale_skipped, 4);
    EXPECT_NEAR(t[4], 0.14, 1e-12);
    for (double at = 0.09; at < 0.8; at += 0.01)
      EXPECT_GE(s.Target(0, at + 0.01).pose.translation().x(),
                s.Target(0, at).pose.translation().x() - 1e-12)
          << "the target moved back at " << at << " s";
    EXPECT_NEAR(s.Target(0, 0.14).pose.translation().x(), 0.10, 1e-9);
  }
}

// Diffusion Policy holds its last target while it waits for a chunk. The
// chunk's commanded action 0 is the command at the observation: the target
// the robot was holding. The switch anchor stands in for it, so the target
// does not jump by the two chunks' disagreement, and actions 1..8 give the
// chunk its eight intervals of motion.
TEST(Scheduler, AtArrivalTheHeldTargetStandsInForTheCommandAtTheObservation) {
  ActionScheduler s = Started(ChunkPlacement::kAtArrival);
  const double d = 0.01;  // c 0.2: the lead after the switch is a quarter of 10 ms
  s.AddChunk(0.0, 0.1, LineChunk(9, 0.0, 0.01), std::vector<double>(8, d), {});
  s.Advance(0.19);
  EXPECT_EQ(s.stats().exhaustions, 1);  // waiting for the next chunk
  const Eigen::Vector3d held = s.Target(0, 0.19).pose.translation();
  EXPECT_NEAR(held.x(), 0.08, 1e-9);
  // The next chunk disagrees by 5 mm about where the arm is commanded now.
  const std::vector<double> times =
      s.AddChunk(0.18, 0.28, LineChunk(9, 0.085, 0.01), std::vector<double>(8, d), {});
  EXPECT_NEAR(times[0], 0.28, 1e-12);
  EXPECT_NEAR((s.Target(0, 0.28).pose.translation() - held).norm(), 0.0, 1e-9);
  EXPECT_EQ(s.stats().stale_skipped, 0);
  // Eight intervals of motion: actions 1..8, the last at 0.28 + 8 d.
  EXPECT_NEAR(s.Target(0, 0.28 + d).pose.translation().x(), 0.095, 1e-9);
  EXPECT_NEAR(s.plan_end_s(), 0.28 + 8 * d, 1e-12);
  EXPECT_EQ(s.plan().back().chunk, 1);
  int of_chunk = 0;
  for (const ScheduledAction& a : s.plan()) of_chunk += a.chunk == 1;
  EXPECT_EQ(of_chunk, 8);
}

TEST(Scheduler, UpcomingGivesTheConditionFromTheNearestAction) {
  ActionScheduler s = Started(ChunkPlacement::kLatencyAware);
  s.AddChunk(0.0, 0.0, LineChunk(16, 0.0, 0.01), std::vector<double>(15, kDelta), {});
  const Eigen::MatrixXd c = s.Upcoming(0.41, 4);  // nearest action: 0.40 s (index 8)
  ASSERT_EQ(c.rows(), 4);
  EXPECT_NEAR(c(0, 0), 0.08, 1e-12);
  EXPECT_NEAR(c(3, 0), 0.11, 1e-12);
  EXPECT_EQ(s.Upcoming(0.70, 4).rows(), 2);  // 0.70, 0.75: the plan ends
}

// A runtime loop on a synthetic clock: chunks of H_p = 16 at interval delta,
// observed when NextObservationTime says, arriving `delay` later. Returns the
// scheduler's statistics after `duration` seconds.
ScheduleStats RunSynthetic(double delta, double delay, double duration) {
  ActionScheduler s = Started(ChunkPlacement::kLatencyAware);
  const std::vector<double> d(15, delta);
  struct Pending {
    double t_obs, t_arrive;
  };
  std::vector<Pending> pending;
  double next_obs = 0.0;
  const double dt = 0.001;
  for (int k = 0; k * dt < duration; ++k) {
    const double now = k * dt;
    while (!pending.empty() && pending.front().t_arrive <= now + 1e-9) {
      const double x = pending.front().t_obs;  // the line continues where the robot is
      s.AddChunk(pending.front().t_obs, pending.front().t_arrive, LineChunk(16, x, delta), d, {});
      pending.erase(pending.begin());
    }
    if (now >= next_obs - 1e-9) {  // the first request at 0, then as scheduled
      pending.push_back({now, now + delay});
      next_obs = NextObservationTime(now, d, 8, 4, delay, dt);
    }
    s.Advance(now);
  }
  return s.stats();
}

TEST(Scheduler, NeverRunsOutAtOrAboveTheLowerBound) {
  const double delay = 0.3;
  const double lb = IntervalLowerBound(delay, 16, 4);  // 25 ms
  for (const double delta : {lb, 1.2 * lb, 2 * lb, 0.05}) {
    const ScheduleStats st = RunSynthetic(delta, delay, 6.0);
    EXPECT_EQ(st.exhaustions, 0) << "delta " << delta;
    EXPECT_GT(st.chunks, 10);
  }
  // Far below the bound the plan runs out before the next chunk arrives.
  const ScheduleStats st = RunSynthetic(0.5 * delay / 16, delay, 6.0);
  EXPECT_GT(st.exhaustions, 0);
  EXPECT_GT(st.exhausted_s, 0.1);
}

TEST(Scheduler, NaiveDeploymentWaitsForEveryChunk) {
  // DP: a chunk of 9 actions (8 intervals) starts when it arrives; the next
  // observation waits until it is used up, so every inference is a pause.
  ActionScheduler s = Started(ChunkPlacement::kAtArrival);
  const double delay = 0.1, dt = 0.001;
  const std::vector<double> d(8, kDelta);
  double arrive = -1;
  for (int k = 0; k * dt < 5.0; ++k) {
    const double now = k * dt;
    if (arrive >= 0 && now >= arrive - 1e-9) {
      s.AddChunk(arrive - delay, arrive, LineChunk(9, 0.0, 0.01), d, {});
      arrive = -1;
    }
    if (arrive < 0 && (s.stats().chunks == 0 || now >= s.plan_end_s() - 1e-9)) arrive = now + delay;
    s.Advance(now);
  }
  const ScheduleStats st = s.stats();
  EXPECT_GE(st.chunks, 9);
  EXPECT_EQ(st.exhaustions, st.chunks - 1 + (arrive >= 0 ? 1 : 0));
  EXPECT_NEAR(st.exhausted_s, delay * st.exhaustions, 0.01 * st.exhaustions + 0.1);
}

TEST(Guidance, ErrorAdaptiveGateUsesBothThresholds) {
  Eigen::Isometry3d a = Eigen::Isometry3d::Identity(), x = a;
  x.translation() = Eigen::Vector3d(0.019, 0, 0);
  x.linear() = Eigen::AngleAxisd(0.049, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const TrackingError e = PoseError(a, x);
  EXPECT_NEAR(e.pos_m, 0.019, 1e-12);
  EXPECT_NEAR(e.rot_rad, 0.049, 1e-9);
  const GuidanceConfig g{1.0, 0.02, 0.05, true};
  EXPECT_EQ(GuidanceWeight(g, {e}, true), 1.0);
  EXPECT_EQ(GuidanceWeight(g, {e}, false), 0.0);               // no condition yet
  EXPECT_EQ(GuidanceWeight(g, {e, {0.021, 0.0}}, true), 0.0);  // any arm off: unguided
  EXPECT_EQ(GuidanceWeight(g, {{0.0, 0.051}}, true), 0.0);
  EXPECT_EQ(GuidanceWeight(g, {{std::nan(""), 0.0}}, true), 0.0);
  GuidanceConfig plain = g;
  plain.error_adaptive = false;
  EXPECT_EQ(GuidanceWeight(plain, {{0.5, 1.0}}, true), 1.0);
  GuidanceConfig off = g;
  off.weight = 0.0;
  EXPECT_EQ(GuidanceWeight(off, {e}, true), 0.0);
}

TEST(SpeedModulation, CriticalFlagsFromTheHeadOrGripperEvents) {
  const Eigen::MatrixXd moving = LineChunk(8, 0, 0.01);
  const Eigen::MatrixXd grasping = LineChunk(8, 0, 0.01, 5);
  Eigen::VectorXd p(8);
  p << 0.1, 0.2, 0.6, 0.9, 0.4, 0.51, 0.0, 0.0;
  const std::vector<bool> head = CriticalFlags(CriticalSource::kHead, moving, p, {0.08});
  EXPECT_EQ(head, (std::vector<bool>{false, false, true, true, false, true, false, false}));
  EXPECT_EQ(CriticalFlags(CriticalSource::kGripperEvent, moving, {}, {0.08}),
            std::vector<bool>(8, false));
  EXPECT_EQ(CriticalFlags(CriticalSource::kGripperEvent, grasping, {}, {0.08}),
            std::vector<bool>(8, true));
  EXPECT_EQ(CriticalFlags(CriticalSource::kNone, grasping, p, {0.08}), std::vector<bool>(8, false));
  EXPECT_THROW(CriticalFlags(CriticalSource::kHead, moving, Eigen::VectorXd(), {0.08}), Error);
  const Eigen::VectorXd c = SpeedFactors({0.25, 1.0, CriticalSource::kHead}, head);
  EXPECT_EQ(c[0], 0.25);
  EXPECT_EQ(c[2], 1.0);
  EXPECT_EQ(ParseEnum<CriticalSource>("gripper"), CriticalSource::kGripperEvent);
  EXPECT_STREQ(EnumName(CriticalSource::kHead), "head");
  try {
    ParseEnum<CriticalSource>("sometimes");
    ADD_FAILURE() << "an unknown source was parsed";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("'none', 'head' or 'gripper', got 'sometimes'"),
              std::string::npos)
        << e.what();
  }
}

TEST(SpeedModulation, IntervalsStretchWhereTheToolWouldOutrunItsSpeedBound) {
  // 1 cm per action at c 0.2 of 50 ms: 1 m/s, twice the 0.5 m/s bound.
  const Eigen::MatrixXd chunk = LineChunk(5, 0.0, 0.01);
  Eigen::VectorXd c = Eigen::VectorXd::Constant(5, 0.2);
  std::vector<double> d = IntervalsFor(c, kDelta, 0.0);
  double first_s = 0.01;
  Eigen::Isometry3d start = Eigen::Isometry3d::Identity();
  start.translation() = Eigen::Vector3d(-0.002, 0.0, 0.3);  // 2 mm behind action 0
  SpeedConfig bound{0.2, 1.0, CriticalSource::kNone, 0.5, 0.0};
  EXPECT_EQ(BoundIntervalsByToolSpeed(bound, chunk, {start}, &d, &first_s), 4);
  for (double interval_s : d) EXPECT_NEAR(interval_s, 0.02, 1e-12);
  EXPECT_NEAR(first_s, 0.01, 1e-12) << "2 mm in 10 ms is within the bound";
  // Within the bound nothing changes; unbounded leaves every interval.
  d = IntervalsFor(c, kDelta, 0.0);
  bound.max_tool_speed_m_s = 2.0;
  EXPECT_EQ(BoundIntervalsByToolSpeed(bound, chunk, {start}, &d, &first_s), 0);
  EXPECT_NEAR(d[0], 0.01, 1e-12);
  bound.max_tool_speed_m_s = 0.0;
  EXPECT_EQ(BoundIntervalsByToolSpeed(bound, chunk, {start}, &d, &first_s), 0);
  // A rotation of 0.1 rad per action under a 2 rad/s bound: 50 ms each.
  Eigen::MatrixXd turning = chunk;
  for (Eigen::Index j = 0; j < turning.rows(); ++j) {
    Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
    p.linear() = Eigen::AngleAxisd(0.1 * static_cast<double>(j), Eigen::Vector3d::UnitZ()).matrix();
    Eigen::Matrix<double, 1, policy::kActionDimsPerArm> row;
    policy::PackAction(p, 0.08, row.data());
    turning.row(j) = row;
  }
  bound.max_tool_angular_speed_rad_s = 2.0;
  first_s = 0.0;  // commanded poses: no interval ends at action 0
  EXPECT_EQ(BoundIntervalsByToolSpeed(bound, turning, {start}, &d, &first_s), 4);
  EXPECT_NEAR(d[3], 0.05, 1e-9);
  EXPECT_EQ(first_s, 0.0);
  // Two arms: each interval as slow as the faster-moving arm needs.
  Eigen::MatrixXd two(5, 2 * policy::kActionDimsPerArm);
  two << LineChunk(5, 0.0, 0.001), LineChunk(5, 0.0, 0.02);
  d = IntervalsFor(c, kDelta, 0.0);
  bound = {0.2, 1.0, CriticalSource::kNone, 1.0, 0.0};
  EXPECT_EQ(BoundIntervalsByToolSpeed(bound, two, {start, start}, &d, nullptr), 4);
  EXPECT_NEAR(d[0], 0.02, 1e-12);
  // Bad bounds and shapes are named.
  bound.max_tool_speed_m_s = -1.0;
  EXPECT_THROW(BoundIntervalsByToolSpeed(bound, chunk, {start}, &d, nullptr), Error);
  bound.max_tool_speed_m_s = 1.0;
  EXPECT_THROW(BoundIntervalsByToolSpeed(bound, chunk, {start, start}, &d, nullptr), Error);
  d.pop_back();
  EXPECT_THROW(BoundIntervalsByToolSpeed(bound, chunk, {start}, &d, nullptr), Error);
}

TEST(Methods, NamesSelectThePapersSettings) {
  const MethodSpec dp = MethodByName("dp");
  EXPECT_EQ(dp.speed.c_fast, 1.0);
  EXPECT_EQ(dp.gains.preset, controller::GainsSetting::Preset::kTeleop);
  EXPECT_EQ(dp.placement, ChunkPlacement::kAtArrival);
  const MethodSpec fast = MethodByName("dp_fast", 0.25);
  EXPECT_EQ(fast.speed.c_fast, 0.25);
  EXPECT_EQ(fast.action_source, policy::ActionSource::kCommanded);
  const MethodSpec sail = MethodByName("sail", 0.3);
  EXPECT_EQ(sail.action_source, policy::ActionSource::kReached);
  EXPECT_TRUE(sail.feed_forward);
  EXPECT_TRUE(sail.bound_interval);
  EXPECT_EQ(sail.guidance.weight, 1.0);
  EXPECT_EQ(sail.speed.c_fast, 0.3);
  // Adaptive speed keeps the tool within half the arm's Cartesian limits;
  // the fixed-speed ablation and the baselines do not bound it.
  EXPECT_EQ(sail.speed.max_tool_speed_m_s, 0.85);
  EXPECT_EQ(sail.speed.max_tool_angular_speed_rad_s, 1.25);
  EXPECT_EQ(MethodByName("sail_no_as", 0.3).speed.max_tool_speed_m_s, 0.0);
  EXPECT_EQ(MethodByName("sail_no_c", 0.3).speed.max_tool_speed_m_s, 0.85);
  EXPECT_EQ(fast.speed.max_tool_speed_m_s, 0.0);
  EXPECT_EQ(sail.speed.c_slow, 1.0);
  EXPECT_EQ(MethodByName("sail_no_hg").gains.preset, controller::GainsSetting::Preset::kTeleop);
  EXPECT_EQ(MethodByName("sail_no_as").speed.source, CriticalSource::kNone);
  EXPECT_EQ(MethodByName("sail_no_c").guidance.weight, 0.0);
  EXPECT_EQ(MethodByName("sail_commanded").action_source, policy::ActionSource::kCommanded);
  const MethodSpec gripper = MethodByName("sail_gripper", 0.4);
  EXPECT_EQ(gripper.speed.source, CriticalSource::kGripperEvent);
  EXPECT_EQ(gripper.speed.c_fast, 0.4);
  EXPECT_EQ(gripper.speed.c_slow, 1.0);
  EXPECT_EQ(gripper.action_source, policy::ActionSource::kReached);
  const MethodSpec awe = MethodByName("awe", 0.25);
  EXPECT_EQ(awe.action_source, policy::ActionSource::kAwe);
  EXPECT_EQ(awe.speed.c_fast, 1.0) << "AWE runs at demo speed";
  EXPECT_EQ(awe.gains.preset, controller::GainsSetting::Preset::kTeleop);
  EXPECT_EQ(awe.guidance.weight, 0.0);
  EXPECT_EQ(MethodByName("aggregated_actions").action_source, policy::ActionSource::kAggregated);
  EXPECT_EQ(MethodByName("aggregated_actions").speed.c_fast, 1.0);
  // ACT: a chunk every step, temporal ensembling with ACT's m, no guidance;
  // SAIL on ACT differs from SAIL only there.
  const MethodSpec act = MethodByName("act", 0.3);
  EXPECT_EQ(act.backbone, policy::Backbone::kAct);
  EXPECT_EQ(act.action_source, policy::ActionSource::kCommanded);
  EXPECT_EQ(act.placement, ChunkPlacement::kAtArrival);
  EXPECT_EQ(act.action_steps, 1);
  EXPECT_EQ(act.ensemble_m, 0.01);
  EXPECT_EQ(act.speed.c_fast, 1.0) << "ACT runs at demo speed";
  EXPECT_EQ(MethodByName("act_fast", 0.3).speed.c_fast, 0.3);
  EXPECT_EQ(MethodByName("act_fast", 0.3).ensemble_m, 0.01);
  const MethodSpec sail_act = MethodByName("sail_act", 0.3);
  EXPECT_EQ(sail_act.backbone, policy::Backbone::kAct);
  EXPECT_EQ(sail_act.action_source, policy::ActionSource::kReached);
  EXPECT_EQ(sail_act.placement, ChunkPlacement::kLatencyAware);
  EXPECT_EQ(sail_act.guidance.weight, 0.0);
  EXPECT_EQ(sail_act.ensemble_m, 0.01);
  EXPECT_EQ(sail_act.speed.source, sail.speed.source);
  EXPECT_EQ(sail_act.speed.c_fast, 0.3);
  EXPECT_TRUE(sail_act.feed_forward && sail_act.bound_interval);
  EXPECT_EQ(sail.ensemble_m, -1.0) << "the diffusion methods keep their guidance instead";
  EXPECT_EQ(dp.backbone, policy::Backbone::kDiffusion);
  EXPECT_EQ(CheckpointKind(sail), "reached");
  EXPECT_EQ(CheckpointKind(sail_act), "act_reached");
  EXPECT_EQ(CheckpointKind(act), "act_commanded");
  for (const std::string& n : MethodNames()) {
    EXPECT_EQ(MethodByName(n).name, n);
    EXPECT_FALSE(MethodByName(n).summary.empty()) << n;
  }
  try {
    MethodByName("dp_turbo");
    ADD_FAILURE() << "an unknown method was accepted";
  } catch (const Error& e) {
    for (const std::string& n : MethodNames())
      EXPECT_NE(std::string(e.what()).find(n), std::string::npos) << e.what();
  }
  EXPECT_THROW(MethodByName("dp_fast", 0.0), Error);
}

// The control step keeps a gripper command within the gripper's limits, which
// a server would otherwise reject: a predicted width a little past either
// end of the stroke, a speed or force above the maximum. 0 speed stays 0
// (the gripper's maximum); an arm without a gripper is left alone.
TEST(ControlStep, AGripperCommandIsKeptWithinTheGrippersLimits) {
  robots::GripperDescription hand;
  hand.joints = {"left", "right"};
  hand.max_width_m = 0.08;
  hand.max_force_n = 70.0;
  hand.max_speed_m_s = 0.2;
  auto within = [&](double width_m, double speed_m_s, double force_n) {
    controller::GripperTarget g;
    g.width_m = width_m;
    g.speed_m_s = speed_m_s;
    g.force_n = force_n;
    return WithinGripperLimits(g, hand);
  };
  EXPECT_EQ(within(-0.003, 0.15, 40).width_m, 0.0);
  EXPECT_EQ(within(0.083, 0.15, 40).width_m, 0.08);
  EXPECT_EQ(within(0.05, 0.15, 40).width_m, 0.05);
  EXPECT_EQ(within(0.05, 0.3, 40).speed_m_s, 0.2);
  EXPECT_EQ(within(0.05, 0.0, 40).speed_m_s, 0.0);
  EXPECT_EQ(within(0.05, 0.15, 100).force_n, 70.0);
  EXPECT_EQ(within(0.05, 0.15, 40).force_n, 40.0);
  controller::GripperTarget g;
  g.width_m = 0.5;
  EXPECT_EQ(WithinGripperLimits(g, robots::GripperDescription{}).width_m, 0.5);
}

}  // namespace
}  // namespace sail::client
