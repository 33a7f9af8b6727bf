// Eigen <-> LibTorch conversions used by the policies (private to policy/src).
#pragma once

#include <ATen/core/Tensor.h>

#include <Eigen/Core>

namespace sail::policy::detail {

// (rows, cols) float32 tensor from a matrix.
at::Tensor MatrixToTensor(const Eigen::MatrixXd& m);
// A 2-D tensor (any floating type) as a matrix.
Eigen::MatrixXd TensorToMatrix(const at::Tensor& t2d);

}  // namespace sail::policy::detail
