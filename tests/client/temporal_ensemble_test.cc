// ACT's temporal ensembling on hand-made chunks: the weights exp(-m i) over
// the chunks that predict an instant (oldest first), the weighted mean, and
// predictions matched by their scheduled execution times, so that at a speed
// factor c < 1 the ensemble averages what every chunk planned for that time,
// not the actions at the same index.
#include "sail/client/temporal_ensemble.h"

#include <gtest/gtest.h>

#include <cmath>

#include "sail/common/check.h"

namespace sail::client {
namespace {

// A chunk of `n` one-value actions planned from `start_s` every `interval_s`,
// action j worth value(time of j).
template <typename F>
ScheduledChunk Chunk(double start_s, double interval_s, int n, F value) {
  ScheduledChunk c;
  c.actions.resize(n, 1);
  for (int j = 0; j < n; ++j) {
    c.times_s.push_back(start_s + j * interval_s);
    c.actions(j, 0) = value(c.times_s.back());
  }
  return c;
}

TEST(TemporalEnsemble, WeighsTheOldestPredictionMostByExpMinusMTimesItsRank) {
  TemporalEnsemble e(0.01);
  e.Add(Chunk(0.0, 0.05, 8, [](double) { return 0.0; }));
  e.Add(Chunk(0.05, 0.05, 8, [](double) { return 1.0; }));
  e.Add(Chunk(0.10, 0.05, 8, [](double) { return 2.0; }));
  const std::vector<double> w = e.WeightsAt(0.2);
  ASSERT_EQ(w.size(), 3u);
  EXPECT_DOUBLE_EQ(w[0], 1.0);
  EXPECT_DOUBLE_EQ(w[1], std::exp(-0.01));
  EXPECT_DOUBLE_EQ(w[2], std::exp(-0.02));
  Eigen::VectorXd a;
  ASSERT_TRUE(e.At(0.2, &a));
  EXPECT_NEAR(a(0), (0 * w[0] + 1 * w[1] + 2 * w[2]) / (w[0] + w[1] + w[2]), 1e-12);
  // Only the chunks that planned an instant weigh in: at 0.02 s the first.
  ASSERT_TRUE(e.At(0.02, &a));
  EXPECT_DOUBLE_EQ(a(0), 0.0);
  EXPECT_EQ(e.WeightsAt(0.02).size(), 1u);
  // After every schedule's end nothing is predicted.
  EXPECT_FALSE(e.At(0.5, &a));
  // m 0 is a plain mean.
  TemporalEnsemble plain(0.0);
  plain.Add(Chunk(0.0, 0.05, 8, [](double) { return 0.0; }));
  plain.Add(Chunk(0.0, 0.05, 8, [](double) { return 1.0; }));
  ASSERT_TRUE(plain.At(0.1, &a));
  EXPECT_DOUBLE_EQ(a(0), 0.5);
}

TEST(TemporalEnsemble, MatchesPredictionsByScheduledTimeNotByIndexAtASpeedFactor) {
  // c 0.5: actions 25 ms apart, a new chunk every 50 ms. Each chunk plans
  // x(t) = t plus its own offset (0, then 1), so what a chunk predicts for t
  // is known exactly.
  TemporalEnsemble e(0.01);
  e.Add(Chunk(0.0, 0.025, 16, [](double t) { return t; }));
  e.Add(Chunk(0.05, 0.025, 16, [](double t) { return t + 1.0; }));
  const double w1 = std::exp(-0.01);
  Eigen::VectorXd a;
  ASSERT_TRUE(e.At(0.1, &a));
  // By time: the first chunk's action 4 (0.1 s) with the second's action 2.
  EXPECT_NEAR(a(0), (0.1 + w1 * 1.1) / (1.0 + w1), 1e-12);
  // By index the second chunk's action 4 would run at 0.15 s (1.15).
  EXPECT_GT(std::abs(a(0) - (0.1 + w1 * 1.15) / (1.0 + w1)), 0.02);
  // Between two scheduled actions a chunk predicts their interpolation.
  ASSERT_TRUE(e.At(0.0625, &a));
  EXPECT_NEAR(a(0), (0.0625 + w1 * 1.0625) / (1.0 + w1), 1e-12);
}

TEST(TemporalEnsemble, ForgetsEndedChunksAndRefusesBadOnes) {
  TemporalEnsemble e;
  e.Add(Chunk(0.0, 0.05, 4, [](double) { return 0.0; }));  // ends at 0.15 s
  e.Add(Chunk(0.1, 0.05, 4, [](double) { return 1.0; }));  // ends at 0.25 s
  e.DropEndedBefore(0.2);
  EXPECT_EQ(e.size(), 1);
  Eigen::VectorXd a;
  ASSERT_TRUE(e.At(0.2, &a));
  EXPECT_DOUBLE_EQ(a(0), 1.0);
  ScheduledChunk backwards = Chunk(0.3, 0.05, 4, [](double) { return 0.0; });
  backwards.times_s[2] = 0.1;
  EXPECT_THROW(e.Add(backwards), Error);
  ScheduledChunk short_times = Chunk(0.3, 0.05, 4, [](double) { return 0.0; });
  short_times.times_s.pop_back();
  EXPECT_THROW(e.Add(short_times), Error);
  ScheduledChunk wide;
  wide.actions = Eigen::MatrixXd::Zero(2, 3);
  wide.times_s = {0.3, 0.35};
  EXPECT_THROW(e.Add(wide), Error);
  EXPECT_THROW(TemporalEnsemble(-0.1), Error);
}

}  // namespace
}  // namespace sail::client
