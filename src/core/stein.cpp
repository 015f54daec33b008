#include "flexarm/core/stein.hpp"

#include "flexarm/core/error.hpp"

namespace flexarm {

std::optional<Mat> solve_stein(const Mat& A, const Mat& Q, double gamma) {
  const auto n = A.rows();
  FLEXARM_CHECK(A.cols() == n && Q.rows() == n && Q.cols() == n, "solve_stein: size mismatch");
  // vec(A^T P A) = (A^T (x) A^T) vec(P)
  Mat L = Mat::Identity(n * n, n * n);
  for (Eigen::Index i = 0; i < n; ++i)
    for (Eigen::Index j = 0; j < n; ++j) L.block(i * n, j * n, n, n) -= gamma * A(j, i) * A.transpose();
  Eigen::FullPivLU<Mat> lu(L);
  if (!lu.isInvertible()) return std::nullopt;
  const Vec p = lu.solve(Eigen::Map<const Vec>(Q.data(), n * n));
  Mat P = Eigen::Map<const Mat>(p.data(), n, n);
  return Mat(0.5 * (P + P.transpose()));
}

}  // namespace flexarm
