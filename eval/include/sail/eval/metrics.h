// The paper's evaluation metrics (appendix "Evaluation Metrics"): success
// rate, throughput with regret, average time of successes, speed-up over
// demonstrations, chunk consistency (CON, WED) and smoothness (SPARC, LDLJ).
// Times in seconds, positions in metres. No simulator in here.
#pragma once

#include <limits>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace sail::eval {

// One finished episode, as the runner records it.
struct EpisodeRecord {
  std::string task, method;
  int scenario = 0, trial = 0;
  bool success = false;
  double time_s = 0.0;   // duration (sim time)
  double t_max_s = 0.0;  // the task's time limit
  double guided_ratio = 0.0;
  int exhaustions = 0;
  double con_m = 0.0, wed_m = 0.0;
  // Smoothness of the first arm's tool speed; NaN when the episode gave no
  // profile to measure (too short, or the tool never moved).
  double sparc = std::numeric_limits<double>::quiet_NaN();
  double ldlj = std::numeric_limits<double>::quiet_NaN();
};

struct Interval {
  double value = 0.0, low = 0.0, high = 0.0;  // estimate and 95 % confidence interval
};

struct Summary {
  int episodes = 0, successes = 0;
  Interval sr;         // Wilson score interval
  Interval tpr;        // mean +- 1.96 standard errors (1/s)
  double atr_s = 0.0;  // NaN when nothing succeeded
  double sod = 0.0;    // mean demo length / ATR (NaN without successes or demo length)
  // Means over the episodes where each is defined (NaN when none is).
  double con_m = 0.0, wed_m = 0.0, sparc = 0.0, ldlj = 0.0;
  int smoothness_left_out = 0;  // episodes without a SPARC (or LDLJ) value
  double guided_ratio = 0.0;
  double exhaustions = 0.0;  // mean per episode
};

// TPR = mean_i(S_i / t_i - (1 - S_i) / t_max).
Summary Summarize(const std::vector<EpisodeRecord>& episodes, double mean_demo_length_s);

// Speed profile (m/s) of positions sampled at fs_hz (rows), by differences of
// successive points.
Eigen::VectorXd SpeedProfile(const Eigen::MatrixXd& positions_m, double fs_hz);

struct SparcConfig {
  int pad_level = 4;        // zero padding to 2^(ceil(log2 N) + pad_level) points
  double cutoff_hz = 10.0;  // upper limit of the arc
  double amplitude_threshold = 0.05;
};
// Spectral arc length of a speed profile (Balasubramanian et al. 2015);
// higher (closer to 0) is smoother. NaN when fewer than two frequencies of
// the band lie above the amplitude threshold (no arc to measure).
// Precondition: at least 2 samples, not all zero.
double Sparc(const Eigen::VectorXd& speed, double fs_hz, const SparcConfig& config = {});

// Log dimensionless jerk of a speed profile: -ln(T^3 / v_peak^2 * integral of
// (d^2 v / dt^2)^2 dt); lower magnitude is smoother.
double Ldlj(const Eigen::VectorXd& speed, double fs_hz);

// A chunk as executed: action positions (rows; the first arm's x y z in the
// first 3 columns) at their scheduled times.
struct TimedChunk {
  std::vector<double> times_s;
  Eigen::MatrixXd positions_m;  // rows = times_s.size(), 3 columns
  double t_switch_s = 0.0;      // when it replaced the previous chunk
};

// CON: mean over switches of the distance between the new chunk's first
// action after the switch and the previous chunk's plan at that time; NaN
// when no new chunk overlaps the plan before it (e.g. DP waiting out every
// inference), which tables show as "-".
double Consistency(const std::vector<TimedChunk>& chunks);

// WED: mean over switches of the weighted distance between consecutive
// chunks where they overlap in time, weights decay^k for the k-th new
// action after the switch (normalised); NaN without any overlap.
double WeightedEuclideanDistance(const std::vector<TimedChunk>& chunks, double decay = 0.9);

}  // namespace sail::eval
