// ACT's temporal ensembling (Zhao et al. 2023, "Learning Fine-Grained
// Bimanual Manipulation with Low-Cost Hardware"): a chunk is predicted at
// every step, and the action executed at time t is the weighted mean of
// every chunk's prediction for t, weight exp(-m i) with i the chunk's rank
// among those that predict t, oldest first (i = 0: the oldest, the largest
// weight; m = 0.01 in ACT).
//
// Predictions are matched by their scheduled execution time, not by their
// index in the chunk: at a speed factor c (or under adaptive speed) a
// chunk's action j runs at its own scheduled time, so the prediction for t
// is the chunk's actions interpolated at t. Under c < 1 two chunks predicted
// one control step apart disagree by index but agree by time.
//
// Actions are rows of num_arms * kActionDimsPerArm values (policy/
// action_encoding.h); the mean of 6-D rotations is re-orthonormalised where
// it is decoded (policy::UnpackPose). Times in seconds on the episode clock.
#pragma once

#include <deque>
#include <vector>

#include <Eigen/Core>

namespace sail::client {

// One predicted chunk as the scheduler placed it: row j of `actions` runs at
// times_s[j] (ascending).
struct ScheduledChunk {
  Eigen::MatrixXd actions;
  std::vector<double> times_s;
};

class TemporalEnsemble {
 public:
  // m >= 0: the weights' decay per rank (0: a plain mean). Throws
  // sail::Error for a negative or non-finite m.
  explicit TemporalEnsemble(double m = 0.01);

  // Adds the newest chunk. Preconditions (sail::Error otherwise): as many
  // times as rows, at least one, ascending and finite; rows as wide as the
  // chunks before.
  void Add(ScheduledChunk chunk);

  // The ensembled action at t_s into *action; false (action untouched) when
  // no chunk's schedule covers t_s (before its first time or after its last).
  // A chunk covers [times_s.front(), times_s.back()] and predicts for t the
  // linear interpolation of its two rows scheduled around t.
  bool At(double t_s, Eigen::VectorXd* action) const;

  // The weights At gives the chunks covering t_s, oldest first (empty: none).
  std::vector<double> WeightsAt(double t_s) const;

  // The robot held still from after_s for by_s (> 0) seconds (a plan ran
  // out before the next chunk arrived): every prediction for a time after
  // after_s is for by_s later, so consecutive chunks still line up by motion.
  void Delay(double after_s, double by_s);

  // Forgets the chunks whose schedules end before t_s: they can no longer
  // contribute (call with the time now to bound the memory).
  void DropEndedBefore(double t_s);

  int size() const { return static_cast<int>(chunks_.size()); }
  double m() const { return m_; }

 private:
  double m_;
  std::deque<ScheduledChunk> chunks_;
};

}  // namespace sail::client
