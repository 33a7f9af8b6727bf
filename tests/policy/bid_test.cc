// BID's selection on hand-made chunks: backward coherence keeps the plan
// the previous chunk made, its decay favours agreement on the nearest steps,
// forward contrast prefers the consensus of the policy's samples and avoids
// what a weak policy would do.
#include "sail/policy/bid.h"

#include <gtest/gtest.h>

#include "sail/common/check.h"

namespace sail::policy {
namespace {

// A chunk of `rows` steps moving one arm along x from x0 at `step` m per row.
Eigen::MatrixXd Line(double x0, double step, int rows = 8) {
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(rows, 10);
  for (int r = 0; r < rows; ++r) {
    a(r, 0) = x0 + step * r;
    a(r, 3) = 1.0;  // rotation: identity columns
    a(r, 7) = 1.0;
    a(r, 9) = 0.08;
  }
  return a;
}

TEST(Bid, RowDistanceCountsPositionsAndGripperInMetresAndRotationAtATenth) {
  const Eigen::MatrixXd a = Line(0.0, 0.0, 1);
  Eigen::VectorXd b = a.row(0);
  b[0] += 0.03;
  b[1] += 0.04;
  EXPECT_NEAR(BidRowDistance(a.row(0), b), 0.05, 1e-12);
  b = a.row(0);
  b[4] += 1.0;  // one unit of the 6-D rotation
  EXPECT_NEAR(BidRowDistance(a.row(0), b), 0.1, 1e-12);
  EXPECT_THROW(BidRowDistance(Eigen::VectorXd::Zero(10), Eigen::VectorXd::Zero(7)), Error);
}

TEST(Bid, BackwardCoherenceChoosesTheCandidateThatKeepsThePlan) {
  BidOverlap overlap;
  overlap.planned = Line(0.10, 0.01, 4);  // what the last chunk planned next
  overlap.rows = 4;
  const std::vector<Eigen::MatrixXd> strong = {Line(0.14, 0.01), Line(0.10, 0.01),
                                               Line(0.06, 0.01)};
  BidConfig config;
  config.samples = 3;
  config.forward_weight = 0.0;
  EXPECT_EQ(BidSelect(strong, {}, overlap, config), 1u);
  EXPECT_NEAR(BackwardCoherence(strong[1], overlap, 0.5), 0.0, 1e-12);
  EXPECT_NEAR(BackwardCoherence(strong[0], overlap, 0.5), 0.04 * (1 + 0.5 + 0.25 + 0.125), 1e-12);
}

TEST(Bid, DecayFavoursAgreementOnTheNearestSteps) {
  BidOverlap overlap;
  overlap.planned = Line(0.0, 0.0, 4);
  overlap.rows = 4;
  Eigen::MatrixXd early = Line(0.0, 0.0), late = Line(0.0, 0.0);
  early(0, 0) = 0.05;  // disagrees at the next step
  late(3, 0) = 0.05;   // disagrees three steps later
  BidConfig config;
  config.forward_weight = 0.0;
  EXPECT_EQ(BidSelect({early, late}, {}, overlap, config), 1u);
  config.decay = 1.0;  // no decay: a tie, the first wins
  EXPECT_EQ(BidSelect({early, late}, {}, overlap, config), 0u);
}

TEST(Bid, ForwardContrastPrefersTheConsensusOfTheSamples) {
  // Four samples near x = 0.1, one outlier at 0.3; no previous chunk.
  const std::vector<Eigen::MatrixXd> strong = {Line(0.30, 0.01), Line(0.10, 0.01), Line(0.11, 0.01),
                                               Line(0.12, 0.01), Line(0.13, 0.01)};
  EXPECT_EQ(BidSelect(strong, {}, BidOverlap{}, BidConfig{}), 3u);  // the cluster's middle
  EXPECT_GT(ForwardContrast(strong, 0, {}), ForwardContrast(strong, 3, {}));
}

TEST(Bid, ForwardContrastMovesAwayFromWhatAWeakPolicyWouldDo) {
  const std::vector<Eigen::MatrixXd> strong = {Line(0.10, 0.01), Line(0.11, 0.01),
                                               Line(0.12, 0.01)};
  EXPECT_EQ(BidSelect(strong, {}, BidOverlap{}, BidConfig{}), 1u);
  // A weak policy going to 0.10: the strong sample farthest from it wins.
  EXPECT_EQ(BidSelect(strong, {Line(0.10, 0.01)}, BidOverlap{}, BidConfig{}), 2u);
}

TEST(Bid, RefusesNoCandidatesAndMixedShapes) {
  const BidOverlap none;
  EXPECT_THROW(BidSelect({}, {}, none, BidConfig{}), Error);
  EXPECT_THROW(BidSelect({Line(0, 0, 8), Line(0, 0, 6)}, {}, none, BidConfig{}), Error);
  BidOverlap too_long;
  too_long.planned = Line(0, 0, 10);
  too_long.rows = 10;
  EXPECT_THROW(BidSelect({Line(0, 0, 8)}, {}, too_long, BidConfig{}), Error);
}

}  // namespace
}  // namespace sail::policy
