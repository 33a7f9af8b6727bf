#include "sail/client/temporal_ensemble.h"

#include <algorithm>
#include <cmath>

#include "sail/common/check.h"

namespace sail::client {
namespace {

bool Covers(const ScheduledChunk& c, double t_s) {
  return t_s >= c.times_s.front() - 1e-12 && t_s <= c.times_s.back() + 1e-12;
}

// The chunk's action at t_s (precondition: Covers(c, t_s)).
Eigen::VectorXd Interpolated(const ScheduledChunk& c, double t_s) {
  const std::vector<double>& t = c.times_s;
  const auto after = std::upper_bound(t.begin(), t.end(), t_s);
  if (after == t.begin()) return c.actions.row(0).transpose();
  if (after == t.end()) return c.actions.row(c.actions.rows() - 1).transpose();
  const Eigen::Index j = (after - t.begin()) - 1;
  const double span = t[static_cast<size_t>(j) + 1] - t[static_cast<size_t>(j)];
  const double u = span > 0 ? (t_s - t[static_cast<size_t>(j)]) / span : 0.0;
  return ((1.0 - u) * c.actions.row(j) + u * c.actions.row(j + 1)).transpose();
}

}  // namespace

TemporalEnsemble::TemporalEnsemble(double m) : m_(m) {
  SAIL_THROW_UNLESS(std::isfinite(m) && m >= 0,
                    "temporal ensemble: the decay m must be finite and >= 0, got " << m);
}

void TemporalEnsemble::Add(ScheduledChunk chunk) {
  const auto rows = static_cast<size_t>(chunk.actions.rows());
  SAIL_THROW_UNLESS(rows >= 1 && chunk.times_s.size() == rows,
                    "temporal ensemble: a chunk of " << rows << " actions has "
                                                     << chunk.times_s.size() << " times");
  for (size_t j = 0; j < rows; ++j) {
    SAIL_THROW_UNLESS(std::isfinite(chunk.times_s[j]),
                      "temporal ensemble: time " << j << " of a chunk is not finite");
    SAIL_THROW_UNLESS(j == 0 || chunk.times_s[j] >= chunk.times_s[j - 1],
                      "temporal ensemble: a chunk's times go back at action "
                          << j << " (" << chunk.times_s[j - 1] << " s, then " << chunk.times_s[j]
                          << " s)");
  }
  SAIL_THROW_UNLESS(chunks_.empty() || chunk.actions.cols() == chunks_.back().actions.cols(),
                    "temporal ensemble: a chunk of " << chunk.actions.cols()
                                                     << " values per action after chunks of "
                                                     << chunks_.back().actions.cols());
  SAIL_THROW_UNLESS(chunk.actions.allFinite(), "temporal ensemble: a chunk has non-finite actions");
  chunks_.push_back(std::move(chunk));
}

std::vector<double> TemporalEnsemble::WeightsAt(double t_s) const {
  std::vector<double> w;
  for (const ScheduledChunk& c : chunks_)
    if (Covers(c, t_s)) w.push_back(std::exp(-m_ * static_cast<double>(w.size())));
  return w;
}

bool TemporalEnsemble::At(double t_s, Eigen::VectorXd* action) const {
  const std::vector<double> weights = WeightsAt(t_s);
  if (weights.empty()) return false;
  Eigen::VectorXd sum = Eigen::VectorXd::Zero(chunks_.front().actions.cols());
  double total = 0.0;
  size_t rank = 0;
  for (const ScheduledChunk& c : chunks_)
    if (Covers(c, t_s)) {
      sum += weights[rank] * Interpolated(c, t_s);
      total += weights[rank++];
    }
  *action = sum / total;
  return true;
}

void TemporalEnsemble::Delay(double after_s, double by_s) {
  SAIL_THROW_UNLESS(std::isfinite(after_s) && std::isfinite(by_s) && by_s >= 0,
                    "temporal ensemble: a delay must be finite and >= 0, got " << by_s << " s");
  for (ScheduledChunk& c : chunks_)
    for (double& t : c.times_s)
      if (t > after_s) t += by_s;
}

void TemporalEnsemble::DropEndedBefore(double t_s) {
  chunks_.erase(std::remove_if(chunks_.begin(), chunks_.end(),
                               [&](const ScheduledChunk& c) { return c.times_s.back() < t_s; }),
                chunks_.end());
}

}  // namespace sail::client
