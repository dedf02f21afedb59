// Eigen views of tensors and raw buffers (row-major), for GEMM and small dense algebra.
#pragma once
#include <Eigen/Core>

#include "tensor/tensor.h"

namespace comac {

using RowMatrix = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using MatrixMap = Eigen::Map<RowMatrix, Eigen::Unaligned, Eigen::OuterStride<>>;
using ConstMatrixMap = Eigen::Map<const RowMatrix, Eigen::Unaligned, Eigen::OuterStride<>>;
using VectorMap = Eigen::Map<Eigen::VectorXf>;
using ConstVectorMap = Eigen::Map<const Eigen::VectorXf>;

inline MatrixMap matrix_map(float* p, int64_t rows, int64_t cols, int64_t ld = 0) {
  return MatrixMap(p, rows, cols, Eigen::OuterStride<>(ld ? ld : cols));
}
inline ConstMatrixMap matrix_map(const float* p, int64_t rows, int64_t cols, int64_t ld = 0) {
  return ConstMatrixMap(p, rows, cols, Eigen::OuterStride<>(ld ? ld : cols));
}
// A 2-D view [rows, cols] of a tensor whose first dimension is rows (the rest flattened).
inline MatrixMap matrix_map(Tensor& t) {
  COMAC_CHECK(t.dim() >= 1, "matrix_map: 0-dimensional tensor");
  return matrix_map(t.data(), t.size(0), t.shape().inner());
}
inline ConstMatrixMap matrix_map(const Tensor& t) {
  COMAC_CHECK(t.dim() >= 1, "matrix_map: 0-dimensional tensor");
  return matrix_map(t.data(), t.size(0), t.shape().inner());
}

}  // namespace comac
