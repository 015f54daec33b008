#include "flexarm/core/zoh.hpp"

#include <unsupported/Eigen/MatrixFunctions>

#include "flexarm/core/error.hpp"

namespace flexarm {

void zoh_discretize(const Mat& A, const Mat& B, double dt, Mat& Ad, Mat& Bd) {
  const auto n = A.rows(), m = B.cols();
  Mat F = Mat::Zero(n + m, n + m);
  F.topLeftCorner(n, n) = A * dt;
  F.topRightCorner(n, m) = B * dt;
  const Mat E = F.exp();
  Ad = E.topLeftCorner(n, n);
  Bd = E.topRightCorner(n, m);
}

SampledLqr zoh_discretize_with_cost(const Mat& A, const Mat& B, const Mat& Q, const Mat& R, double dt) {
  const auto n = A.rows(), m = B.cols(), nz = n + m;
  FLEXARM_CHECK(Q.rows() == n && R.rows() == m && B.rows() == n, "zoh_discretize_with_cost: dimensions");
  Mat Z = Mat::Zero(nz, nz);
  Z.topLeftCorner(n, n) = A;
  Z.topRightCorner(n, m) = B;
  Mat W = Mat::Zero(nz, nz);
  W.topLeftCorner(n, n) = Q;
  W.bottomRightCorner(m, m) = R;
  Mat H = Mat::Zero(2 * nz, 2 * nz);
  H.topLeftCorner(nz, nz) = -Z.transpose() * dt;
  H.topRightCorner(nz, nz) = W * dt;
  H.bottomRightCorner(nz, nz) = Z * dt;
  const Mat E = H.exp();
  const Mat F22 = E.bottomRightCorner(nz, nz);
  Mat Wd = F22.transpose() * E.topRightCorner(nz, nz);
  Wd = 0.5 * (Wd + Wd.transpose());
  SampledLqr s;
  s.Ad = F22.topLeftCorner(n, n);
  s.Bd = F22.topRightCorner(n, m);
  s.Qd = Wd.topLeftCorner(n, n);
  s.Sd = Wd.topRightCorner(n, m);
  s.Rd = Wd.bottomRightCorner(m, m);
  return s;
}

}  // namespace flexarm
