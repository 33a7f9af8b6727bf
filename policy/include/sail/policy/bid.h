// Bidirectional Decoding (BID, Liu et al. 2024): at each decision, sample
// several action chunks and execute the one that (i) agrees with what the
// previous chunk planned for the same future steps (backward coherence) and
// (ii) lies close to the other samples of the policy and far from samples
// of a weaker policy, e.g. an early checkpoint (forward contrast). The
// paper's BID-Fast baseline is DP-Fast with this selection.
// Pure functions on raw action chunks; no LibTorch, no simulator.
#pragma once

#include <vector>

#include <Eigen/Core>

namespace sail::policy {

struct BidConfig {
  int samples = 0;     // candidates per decision; < 2: BID off
  double decay = 0.5;  // rho: overlap step k weighs rho^k in backward coherence
  // Weight of the forward-contrast term against backward coherence.
  double forward_weight = 1.0;
};

// What the previous chunk planned for the steps a new chunk covers: the rows
// of `planned` at the new chunk's row times, and how many rows overlap (the
// first `rows` of the new chunk). rows == 0: nothing to be coherent with.
struct BidOverlap {
  Eigen::MatrixXd planned;  // (rows, action_dim), raw units
  int rows = 0;
};

// The distance BID compares chunks by, per row: Euclidean over every arm's
// position (m) and gripper width (m), with the 6-D rotation entries counted
// as 0.1 m per unit (a unit is roughly 60 degrees). `a`, `b`: rows of
// kActionDimsPerArm columns per arm.
double BidRowDistance(const Eigen::VectorXd& a, const Eigen::VectorXd& b);

// Backward coherence of `candidate`: sum over k < overlap.rows of
// decay^k * BidRowDistance(candidate row k, planned row k); 0 without overlap.
double BackwardCoherence(const Eigen::MatrixXd& candidate, const BidOverlap& overlap, double decay);

// Forward contrast of candidate i among `strong`: its mean chunk distance
// (mean row distance) to the other strong samples minus its mean distance
// to the `weak` samples (that term is 0 without weak samples).
double ForwardContrast(const std::vector<Eigen::MatrixXd>& strong, size_t i,
                       const std::vector<Eigen::MatrixXd>& weak);

// Index of the strong candidate with the least
// BackwardCoherence + forward_weight * ForwardContrast. Preconditions: at
// least one strong candidate; all chunks of one shape. Throws sail::Error
// otherwise.
size_t BidSelect(const std::vector<Eigen::MatrixXd>& strong,
                 const std::vector<Eigen::MatrixXd>& weak, const BidOverlap& overlap,
                 const BidConfig& config);

}  // namespace sail::policy
