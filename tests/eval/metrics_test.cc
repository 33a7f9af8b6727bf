// Metrics against the reference values in the design brief and hand-made
// episode sets, chunk sequences and profiles.
#include "sail/eval/metrics.h"

#include <gtest/gtest.h>

#include <cmath>

#include "sail/common/check.h"

namespace sail::eval {
namespace {

// v = exp(-5 t^2), t in [-1, 1) step 0.01 (fs 100 Hz).
Eigen::VectorXd Bell() {
  Eigen::VectorXd v(200);
  for (int k = 0; k < 200; ++k) {
    const double t = -1.0 + 0.01 * k;
    v[k] = std::exp(-5 * t * t);
  }
  return v;
}

TEST(Smoothness, SparcAndLdljMatchTheReferenceValues) {
  EXPECT_NEAR(Sparc(Bell(), 100.0, {4, 10.0, 0.05}), -1.41403, 1e-4);
  EXPECT_NEAR(Ldlj(Bell(), 100.0), -5.81636, 1e-4);
}

TEST(Smoothness, AJerkyProfileScoresWorse) {
  Eigen::VectorXd jerky = Bell();
  for (int k = 0; k < 200; k += 10) jerky[k] *= 0.5;  // periodic dips
  EXPECT_LT(Sparc(jerky, 100.0), Sparc(Bell(), 100.0));
  EXPECT_LT(Ldlj(jerky, 100.0), Ldlj(Bell(), 100.0));
  EXPECT_THROW(Sparc(Eigen::VectorXd::Zero(10), 100.0), Error);
}

TEST(Smoothness, SpeedProfileFromPositions) {
  Eigen::MatrixXd p(3, 3);
  p << 0, 0, 0, 0.03, 0.04, 0, 0.03, 0.04, 0;
  const Eigen::VectorXd v = SpeedProfile(p, 10.0);
  ASSERT_EQ(v.size(), 2);
  EXPECT_NEAR(v[0], 0.5, 1e-12);
  EXPECT_NEAR(v[1], 0.0, 1e-12);
}

TEST(Summary, ThroughputWithRegretAndTimes) {
  std::vector<EpisodeRecord> e(4);
  for (auto& r : e) r.t_max_s = 40.0;
  e[0].success = true, e[0].time_s = 10.0;
  e[1].success = true, e[1].time_s = 20.0;
  e[2].success = false, e[2].time_s = 40.0;
  e[3].success = false, e[3].time_s = 40.0;
  const Summary s = Summarize(e, 30.0);
  EXPECT_EQ(s.successes, 2);
  EXPECT_DOUBLE_EQ(s.sr.value, 0.5);
  EXPECT_LT(s.sr.low, 0.5);
  EXPECT_GT(s.sr.high, 0.5);
  EXPECT_NEAR(s.tpr.value, (0.1 + 0.05 - 0.025 - 0.025) / 4, 1e-12);
  EXPECT_DOUBLE_EQ(s.atr_s, 15.0);
  EXPECT_DOUBLE_EQ(s.sod, 2.0);
  // Nothing succeeded: no ATR or SOD, TPR the regret alone.
  const Summary f = Summarize({e[2], e[3]}, 30.0);
  EXPECT_TRUE(std::isnan(f.atr_s));
  EXPECT_DOUBLE_EQ(f.tpr.value, -0.025);
  EXPECT_DOUBLE_EQ(f.sr.low, 0.0);
}

TimedChunk Chunk(double t0, double x0, double slope, double t_switch) {
  TimedChunk c;
  c.t_switch_s = t_switch;
  c.positions_m.resize(8, 3);
  for (int j = 0; j < 8; ++j) {
    c.times_s.push_back(t0 + 0.05 * j);
    c.positions_m.row(j) << x0 + slope * 0.05 * j, 0, 0;
  }
  return c;
}

TEST(Consistency, ZeroForChunksOnOneLineAndTheGapOtherwise) {
  // Both chunks lie on x = t: consistent.
  const std::vector<TimedChunk> same{Chunk(0.0, 0.0, 1.0, 0.0), Chunk(0.2, 0.2, 1.0, 0.2)};
  EXPECT_NEAR(Consistency(same), 0.0, 1e-12);
  EXPECT_NEAR(WeightedEuclideanDistance(same), 0.0, 1e-12);
  // The second chunk 1 cm off: CON and WED are 1 cm.
  const std::vector<TimedChunk> off{Chunk(0.0, 0.0, 1.0, 0.0), Chunk(0.2, 0.21, 1.0, 0.2)};
  EXPECT_NEAR(Consistency(off), 0.01, 1e-12);
  EXPECT_NEAR(WeightedEuclideanDistance(off), 0.01, 1e-12);
  // Diverging: the distance grows along the overlap; WED weighs it in.
  const std::vector<TimedChunk> diverge{Chunk(0.0, 0.0, 1.0, 0.0), Chunk(0.2, 0.2, -1.0, 0.2)};
  EXPECT_NEAR(Consistency(diverge), 0.1, 1e-12);  // first action after the switch: 0.25 s
  EXPECT_GT(WeightedEuclideanDistance(diverge), Consistency(diverge));
  // The second chunk starts after the first one's plan ended: no overlap,
  // undefined rather than perfectly consistent.
  const std::vector<TimedChunk> apart{Chunk(0.0, 0.0, 1.0, 0.0), Chunk(1.0, 5.0, 1.0, 1.0)};
  EXPECT_TRUE(std::isnan(Consistency(apart)));
  EXPECT_TRUE(std::isnan(WeightedEuclideanDistance(apart)));
}

TEST(Summary, ConsistencyAveragesTheEpisodesWhereItIsDefined) {
  EpisodeRecord a;
  a.time_s = a.t_max_s = 10.0;
  EpisodeRecord b = a, c = a;
  a.con_m = 0.01;
  b.con_m = 0.03;
  c.con_m = std::nan("");
  EXPECT_DOUBLE_EQ(Summarize({a, b, c}, 5.0).con_m, 0.02);
  EXPECT_TRUE(std::isnan(Summarize({c}, 5.0).con_m));
}

// An episode too short for a speed profile has no smoothness: it is left
// out of the means and counted, not averaged in as a 0 (perfectly smooth).
TEST(Summary, SmoothnessLeavesOutEpisodesWithoutAProfileAndCountsThem) {
  EpisodeRecord a;
  a.time_s = a.t_max_s = 10.0;
  EpisodeRecord b = a, c = a;
  a.sparc = -2.0, a.ldlj = -8.0;
  b.sparc = -4.0, b.ldlj = -10.0;
  EXPECT_TRUE(std::isnan(c.sparc) && std::isnan(c.ldlj));  // unmeasured by default
  const Summary s = Summarize({a, b, c}, 5.0);
  EXPECT_DOUBLE_EQ(s.sparc, -3.0);
  EXPECT_DOUBLE_EQ(s.ldlj, -9.0);
  EXPECT_EQ(s.smoothness_left_out, 1);
  EXPECT_TRUE(std::isnan(Summarize({c}, 5.0).sparc));
  // A flat spectrum has no arc above the threshold: SPARC is undefined.
  Eigen::VectorXd spike = Eigen::VectorXd::Zero(64);
  spike[0] = 1.0;
  EXPECT_TRUE(std::isnan(Sparc(spike, 100.0, {4, 10.0, 1.5})));
}

}  // namespace
}  // namespace sail::eval
