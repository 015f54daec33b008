#include "flexarm/identification/subspace.hpp"

#include <Eigen/QR>
#include <Eigen/SVD>
#include <fmt/format.h>

#include "flexarm/core/error.hpp"

namespace flexarm {
namespace {

/// Block Hankel matrix: block row i, column j = w(start + i + j)^T (w: N x q), s block rows, cols columns.
Mat hankel(const Mat& w, int start, int s, int cols) {
  const auto q = w.cols();
  Mat H(s * q, cols);
  for (int i = 0; i < s; ++i)
    for (int j = 0; j < cols; ++j) H.block(i * q, j, q, 1) = w.row(start + i + j).transpose();
  return H;
}

/// Regressor of y(t) on (x0, vec B, vec D) for fixed A, C: y = Phi theta, theta = [x0; vec(B); vec(D)].
Mat output_regressor(const Mat& A, const Mat& C, const Mat& u, bool with_x0, bool with_bd) {
  const auto N = u.rows(), m = u.cols(), n = A.rows(), p = C.rows();
  const auto cols = (with_x0 ? n : 0) + (with_bd ? n * m + p * m : 0);
  Mat Phi = Mat::Zero(N * p, cols);
  Mat CA = C;                     // C A^t
  Mat S = Mat::Zero(n, n * m);    // x(t) = A^t x0 + S(t) vec(B): S(t+1) = A S(t) + kron(u(t)^T, I_n)
  for (Eigen::Index t = 0; t < N; ++t) {
    Eigen::Index c = 0;
    if (with_x0) {
      Phi.block(t * p, 0, p, n) = CA;
      c = n;
    }
    if (with_bd) {
      Phi.block(t * p, c, p, n * m) = C * S;
      for (Eigen::Index j = 0; j < m; ++j) Phi.block(t * p, c + n * m + j * p, p, p) = u(t, j) * Mat::Identity(p, p);
      Mat Sn = A * S;
      for (Eigen::Index j = 0; j < m; ++j) Sn.block(0, j * n, n, n) += u(t, j) * Mat::Identity(n, n);
      S = Sn;
    }
    CA = CA * A;
  }
  return Phi;
}

Vec stacked(const Mat& y) {  // [y(0); y(1); ...]
  Vec v(y.size());
  for (Eigen::Index t = 0; t < y.rows(); ++t) v.segment(t * y.cols(), y.cols()) = y.row(t).transpose();
  return v;
}

}  // namespace

SubspaceResult po_moesp(const Mat& u, const Mat& y, int n, int s) {
  const auto N = u.rows(), m = u.cols(), p = y.cols();
  if (y.rows() != N) throw InputError(fmt::format("po_moesp: u has {} rows, y has {}", N, y.rows()));
  if (s < 1 || n < 1 || n >= s * p)
    throw InputError(fmt::format("po_moesp: order {} needs block rows s with s * outputs > order (s = {}, outputs = {})",
                                 n, s, p));
  const int cols = static_cast<int>(N) - 2 * s + 1;
  if (cols < 2 * s * static_cast<int>(m + p))
    throw InputError(fmt::format("po_moesp: {} samples are too few for {} block rows", N, s));
  const Mat Up = hankel(u, 0, s, cols), Uf = hankel(u, s, s, cols), Yp = hankel(y, 0, s, cols),
            Yf = hankel(y, s, s, cols);
  const auto ru = s * m, rz = s * (m + p), ry = s * p;
  Mat M(ru + rz + ry, cols);
  M << Uf, Up, Yp, Yf;
  // LQ of M from the QR of M^T: M = R^T Q^T, L = R^T lower triangular.
  const Eigen::HouseholderQR<Mat> qr(M.transpose());
  const Mat L = qr.matrixQR().topRows(M.rows()).triangularView<Eigen::Upper>().transpose();
  const Mat L32 = L.block(ru + rz, ru, ry, rz);
  const Eigen::JacobiSVD<Mat> svd(L32, Eigen::ComputeThinU);
  SubspaceResult out;
  out.block_rows = s;
  out.singular_values = svd.singularValues();
  const Mat Un = svd.matrixU().leftCols(n);
  const Vec sq = svd.singularValues().head(n).cwiseSqrt();
  const Mat Gamma = Un * sq.asDiagonal();
  StateSpaceModel& md = out.model;
  md.C = Gamma.topRows(p);
  md.A = Gamma.topRows((s - 1) * p).completeOrthogonalDecomposition().solve(Gamma.bottomRows((s - 1) * p));
  const Mat Phi = output_regressor(md.A, md.C, u, true, true);
  const Vec theta = Phi.colPivHouseholderQr().solve(stacked(y));
  md.x0 = theta.head(n);
  md.B = Eigen::Map<const Mat>(theta.data() + n, n, m);
  md.D = Eigen::Map<const Mat>(theta.data() + n + n * m, p, m);
  return out;
}

Mat simulate(const StateSpaceModel& md, const Mat& u) {
  Mat y(u.rows(), md.C.rows());
  Vec x = md.x0;
  for (Eigen::Index t = 0; t < u.rows(); ++t) {
    y.row(t) = (md.C * x + md.D * u.row(t).transpose()).transpose();
    x = md.A * x + md.B * u.row(t).transpose();
  }
  return y;
}

Vec fit_initial_state(const StateSpaceModel& md, const Mat& u, const Mat& y) {
  StateSpaceModel zero = md;
  zero.x0 = Vec::Zero(md.A.rows());
  const Mat y0 = simulate(zero, u);
  const Mat Phi = output_regressor(md.A, md.C, u, true, false);
  return Phi.colPivHouseholderQr().solve(stacked(y - y0));
}

Vec fit_percent(const Mat& y, const Mat& yhat) {
  Vec f(y.cols());
  for (Eigen::Index j = 0; j < y.cols(); ++j) {
    const Vec c = y.col(j).array() - y.col(j).mean();
    f(j) = 100.0 * (1.0 - (y.col(j) - yhat.col(j)).norm() / c.norm());
  }
  return f;
}

Vec vaf_percent(const Mat& y, const Mat& yhat) {
  Vec f(y.cols());
  auto var = [](const Vec& v) { return (v.array() - v.mean()).square().sum() / static_cast<double>(v.size()); };
  for (Eigen::Index j = 0; j < y.cols(); ++j) f(j) = 100.0 * (1.0 - var(y.col(j) - yhat.col(j)) / var(y.col(j)));
  return f;
}

}  // namespace flexarm
