#include "sail/policy/normalizer.h"

#include <algorithm>

#include "sail/common/check.h"

namespace sail::policy {

LimitsNormalizer LimitsNormalizer::Fit(const Eigen::MatrixXd& data, double min_range) {
  SAIL_THROW_UNLESS(data.rows() > 0 && data.cols() > 0, "normaliser: no data to fit");
  SAIL_THROW_UNLESS(data.allFinite(), "normaliser: data contains NaN or inf");
  return FromLimits(data.colwise().minCoeff(), data.colwise().maxCoeff(), min_range);
}

LimitsNormalizer LimitsNormalizer::FromLimits(const Eigen::VectorXd& lo, const Eigen::VectorXd& hi,
                                              double min_range) {
  SAIL_THROW_UNLESS(lo.size() > 0 && lo.size() == hi.size(),
                    "normaliser: " << lo.size() << " lower and " << hi.size() << " upper limits");
  SAIL_THROW_UNLESS(lo.allFinite() && hi.allFinite() && (lo.array() <= hi.array()).all(),
                    "normaliser: limits must be finite with lower <= upper");
  LimitsNormalizer n;
  n.scale_.resize(lo.size());
  n.offset_.resize(lo.size());
  for (Eigen::Index i = 0; i < lo.size(); ++i) {
    const double range = std::max({hi[i] - lo[i], min_range, 1e-9});
    n.scale_[i] = 2.0 / range;
    n.offset_[i] = -n.scale_[i] * (lo[i] + hi[i]) / 2.0;  // the range's middle maps to 0
  }
  return n;
}

LimitsNormalizer LimitsNormalizer::FromParams(Eigen::VectorXd scale, Eigen::VectorXd offset) {
  SAIL_THROW_UNLESS(
      scale.size() == offset.size() && scale.size() > 0,
      "normaliser: " << scale.size() << " scales and " << offset.size() << " offsets");
  SAIL_THROW_UNLESS(scale.allFinite() && offset.allFinite() && (scale.array().abs() > 0).all(),
                    "normaliser: scales must be finite and non-zero");
  LimitsNormalizer n;
  n.scale_ = std::move(scale);
  n.offset_ = std::move(offset);
  return n;
}

Eigen::MatrixXd LimitsNormalizer::Normalize(const Eigen::MatrixXd& x) const {
  SAIL_THROW_UNLESS(x.cols() == dims(),
                    "normaliser: " << x.cols() << " columns, fitted on " << dims());
  return (x.array().rowwise() * scale_.transpose().array()).rowwise() + offset_.transpose().array();
}

Eigen::MatrixXd LimitsNormalizer::Unnormalize(const Eigen::MatrixXd& y) const {
  SAIL_THROW_UNLESS(y.cols() == dims(),
                    "normaliser: " << y.cols() << " columns, fitted on " << dims());
  return (y.array().rowwise() - offset_.transpose().array()).rowwise() / scale_.transpose().array();
}

}  // namespace sail::policy
