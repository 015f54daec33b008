#include "flexarm/learning/q_critic.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include <fmt/format.h>

#include "flexarm/core/error.hpp"
#include "flexarm/learning/quadratic_critic.hpp"

namespace flexarm {

Mat q_td_rows(const Mat& X, const Mat& U, const Mat& Xn, double gamma, const Mat& K) {
  const auto n = X.rows(), m = U.rows(), nz = n + m, N = X.cols();
  const int nb = quadratic_basis_size(static_cast<int>(nz));
  Mat Phi(N, nb);
  Vec a(nb), b(nb), z(nz), zn(nz);
  for (Eigen::Index k = 0; k < N; ++k) {
    z << X.col(k), U.col(k);
    zn << Xn.col(k), -K * Xn.col(k);
    quadratic_basis(z, a);
    quadratic_basis(zn, b);
    Phi.row(k) = (a - gamma * b).transpose();
  }
  return Phi;
}

QCritic evaluate_q_function(const Mat& X, const Mat& U, const Mat& Xn, const Mat& Qd, const Mat& Rd, const Mat& K,
                            const QCriticOptions& o) {
  const auto n = X.rows(), m = U.rows(), nz = n + m, N = X.cols();
  FLEXARM_CHECK(U.cols() == N && Xn.cols() == N && Xn.rows() == n && K.rows() == m && K.cols() == n,
                "evaluate_q_function: shapes");
  FLEXARM_CHECK(o.horizon >= 1 && o.gamma > 0 && o.gamma <= 1, "evaluate_q_function: horizon or gamma");
  const int nb = quadratic_basis_size(static_cast<int>(nz));
  const int p = nb + (o.affine ? static_cast<int>(nz) + 1 : 0);
  QCritic c;
  c.unknowns = p;
  Mat Phi(N, p);
  Phi.leftCols(nb) = q_td_rows(X, U, Xn, o.gamma, K);
  Vec y(N), z(nz), zn(nz);
  for (Eigen::Index k = 0; k < N; ++k) {
    if (o.affine) {
      z << X.col(k), U.col(k);
      zn << Xn.col(k), -K * Xn.col(k);
      Phi.row(k).segment(nb, nz) = (z - o.gamma * zn).transpose();
      Phi(k, p - 1) = 1.0;
    }
    y(k) = X.col(k).dot(Qd * X.col(k)) + U.col(k).dot(Rd * U.col(k));
  }
  if (o.horizon > 1) {
    // Sliding sums of M rows, row k + j weighed gamma^j; the constant column is summed alike, so its
    // weight stays the same unknown.
    const Eigen::Index M = o.horizon, R = N - M + 1;
    if (R < 1) {
      c.reason = fmt::format("{} transitions for a {}-step critic", N, M);
      return c;
    }
    Mat S = Mat::Zero(R, p);
    Vec ys = Vec::Zero(R);
    if (o.gamma == 1.0) {
      // A running sum: S_k = S_{k-1} + row_{k+M-1} - row_{k-1}.
      for (Eigen::Index j = 0; j < M; ++j) {
        S.row(0) += Phi.row(j);
        ys(0) += y(j);
      }
      for (Eigen::Index k = 1; k < R; ++k) {
        S.row(k) = S.row(k - 1) + Phi.row(k + M - 1) - Phi.row(k - 1);
        ys(k) = ys(k - 1) + y(k + M - 1) - y(k - 1);
      }
    } else {
      for (Eigen::Index k = 0; k < R; ++k) {
        double g = 1.0;
        for (Eigen::Index j = 0; j < M; ++j, g *= o.gamma) {
          S.row(k) += g * Phi.row(k + j);
          ys(k) += g * y(k + j);
        }
      }
    }
    Phi = std::move(S);
    y = std::move(ys);
  }
  const Regression reg = solve_regression(Phi, y, o.rank_tol, Phi.rows() > 4 * p);
  c.rank = reg.rank;
  c.condition = reg.condition;
  if (!reg.ok) {
    c.reason = reg.reason;
    return c;
  }
  c.H = weights_to_matrix(reg.w.head(nb), static_cast<int>(nz));
  c.h = o.affine ? Vec(0.5 * reg.w.segment(nb, nz)) : Vec(Vec::Zero(nz));
  c.offset = o.affine ? reg.w(p - 1) : 0.0;
  const Mat Huu = c.H.bottomRightCorner(m, m);
  const Eigen::LLT<Mat> llt(Huu);
  if (llt.info() != Eigen::Success) {
    c.reason = "H_uu of the Q-function is not positive definite";
    return c;
  }
  c.K_greedy = llt.solve(c.H.bottomLeftCorner(m, n));
  Mat T(nz, n);
  T << Mat::Identity(n, n), -K;
  c.P = T.transpose() * c.H * T;
  c.P = 0.5 * (c.P + c.P.transpose());
  c.ok = true;
  return c;
}

Mat actor_step(const Mat& K, const QCritic& critic, double step) {
  FLEXARM_CHECK(critic.ok, "actor_step: the critic failed");
  return K + step * (critic.K_greedy - K);
}

}  // namespace flexarm
