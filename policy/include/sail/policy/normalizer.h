// The "limits" normaliser of Diffusion Policy: each column mapped linearly
// from its [min, max] over the dataset to [-1, 1]. A column whose range is
// below `min_range` is scaled as if its range were min_range (centred on 0):
// otherwise a nearly constant column (a resting object's height, the small
// quaternion components of a top-down tool) turns millimetre noise into
// inputs far outside [-1, 1] at run time. Stored with the model.
#pragma once

#include <Eigen/Core>
#include <string>

namespace sail::policy {

class LimitsNormalizer {
 public:
  LimitsNormalizer() = default;
  // Fits on rows of `data` (N x D). Throws sail::Error for empty or non-finite data.
  static LimitsNormalizer Fit(const Eigen::MatrixXd& data, double min_range = 0.05);
  // From per-column limits already found (lo <= hi), with Fit's min_range rule.
  static LimitsNormalizer FromLimits(const Eigen::VectorXd& lo, const Eigen::VectorXd& hi,
                                     double min_range = 0.05);
  static LimitsNormalizer FromParams(Eigen::VectorXd scale, Eigen::VectorXd offset);

  // y = x * scale + offset, row-wise. Precondition: x.cols() == dims().
  Eigen::MatrixXd Normalize(const Eigen::MatrixXd& x) const;
  Eigen::MatrixXd Unnormalize(const Eigen::MatrixXd& y) const;
  int dims() const { return static_cast<int>(scale_.size()); }
  const Eigen::VectorXd& scale() const { return scale_; }
  const Eigen::VectorXd& offset() const { return offset_; }

 private:
  Eigen::VectorXd scale_, offset_;
};

}  // namespace sail::policy
