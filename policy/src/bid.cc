#include "sail/policy/bid.h"

#include <cmath>
#include <limits>

#include "sail/common/check.h"
#include "sail/policy/action_encoding.h"

namespace sail::policy {
namespace {

constexpr double kRotationScale_m = 0.1;

// Mean row distance between two chunks of one shape.
double ChunkDistance(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  double sum = 0.0;
  for (Eigen::Index r = 0; r < a.rows(); ++r) sum += BidRowDistance(a.row(r), b.row(r));
  return a.rows() > 0 ? sum / static_cast<double>(a.rows()) : 0.0;
}

}  // namespace

double BidRowDistance(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  SAIL_THROW_UNLESS(
      a.size() == b.size() && a.size() % kActionDimsPerArm == 0,
      "BID: action rows of " << a.size() << " and " << b.size() << " values (10 per arm expected)");
  double sq = 0.0;
  for (Eigen::Index c = 0; c < a.size(); ++c) {
    const Eigen::Index k = c % kActionDimsPerArm;
    const double scale = (k >= 3 && k < 9) ? kRotationScale_m : 1.0;  // 3..8: the 6-D rotation
    const double d = scale * (a[c] - b[c]);
    sq += d * d;
  }
  return std::sqrt(sq);
}

double BackwardCoherence(const Eigen::MatrixXd& candidate, const BidOverlap& overlap,
                         double decay) {
  SAIL_THROW_UNLESS(overlap.rows <= candidate.rows() && overlap.rows <= overlap.planned.rows(),
                    "BID: an overlap of " << overlap.rows << " rows with a chunk of "
                                          << candidate.rows() << " rows");
  double loss = 0.0, weight = 1.0;
  for (int k = 0; k < overlap.rows; ++k) {
    loss += weight * BidRowDistance(candidate.row(k), overlap.planned.row(k));
    weight *= decay;
  }
  return loss;
}

double ForwardContrast(const std::vector<Eigen::MatrixXd>& strong, size_t i,
                       const std::vector<Eigen::MatrixXd>& weak) {
  SAIL_THROW_UNLESS(i < strong.size(), "BID: candidate " << i << " of " << strong.size());
  double positive = 0.0, negative = 0.0;
  for (size_t j = 0; j < strong.size(); ++j)
    if (j != i) positive += ChunkDistance(strong[i], strong[j]);
  if (strong.size() > 1) positive /= static_cast<double>(strong.size() - 1);
  for (const Eigen::MatrixXd& w : weak) negative += ChunkDistance(strong[i], w);
  if (!weak.empty()) negative /= static_cast<double>(weak.size());
  return positive - negative;
}

size_t BidSelect(const std::vector<Eigen::MatrixXd>& strong,
                 const std::vector<Eigen::MatrixXd>& weak, const BidOverlap& overlap,
                 const BidConfig& config) {
  SAIL_THROW_UNLESS(!strong.empty(), "BID: no candidate chunks");
  for (const auto& set : {&strong, &weak})
    for (const Eigen::MatrixXd& c : *set)
      SAIL_THROW_UNLESS(c.rows() == strong[0].rows() && c.cols() == strong[0].cols(),
                        "BID: candidate chunks of different shapes ("
                            << c.rows() << "x" << c.cols() << " and " << strong[0].rows() << "x"
                            << strong[0].cols() << ")");
  SAIL_THROW_UNLESS(config.decay >= 0.0 && config.decay <= 1.0 && config.forward_weight >= 0.0,
                    "BID: decay must be in [0, 1] and forward_weight >= 0");
  size_t best = 0;
  double best_loss = std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < strong.size(); ++i) {
    const double loss = BackwardCoherence(strong[i], overlap, config.decay) +
                        config.forward_weight * ForwardContrast(strong, i, weak);
    if (loss < best_loss) {
      best_loss = loss;
      best = i;
    }
  }
  return best;
}

}  // namespace sail::policy
