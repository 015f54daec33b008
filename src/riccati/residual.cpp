// The Riccati residual Res(X) of a normalized() problem: in double-double (certified; core/dd_matrix's
// error-free products) and in double (the corrections of large problems).
//   continuous: Res = Q + A^T X + X A - F R^-1 F^T,            F = X B + S
//   discrete:   Res = A^T X A - X - F W^-1 F^T + Q,            F = A^T X B + S, W = R + B^T X B
#include <Eigen/Cholesky>

#include "flexarm/core/dd_matrix.hpp"
#include "riccati/riccati_internal.hpp"

namespace flexarm::riccati_detail {

Mat residual_double(const RiccatiProblem& p, const Mat& X) {
  if (is_continuous(p)) {
    const Mat F = X * p.B + p.S;
    const Mat AX = p.A.transpose() * X;
    // X A = (A^T X)^T for a symmetric X: one n^3 product instead of two.
    return p.Q + AX + (X == X.transpose() ? Mat(AX.transpose()) : Mat(X * p.A)) - F * p.R.ldlt().solve(F.transpose());
  }
  const Mat F = p.A.transpose() * X * p.B + p.S;
  const Mat W = p.R + p.B.transpose() * X * p.B;
  return p.A.transpose() * X * p.A - X - F * W.ldlt().solve(F.transpose()) + p.Q;
}

Mat residual_matrix(const RiccatiProblem& p, const Mat& X) {
  const Mat At = p.A.transpose();
  if (is_continuous(p)) {
    const DdMat AX = exact_product(At, X);
    const DdMat XA = X == X.transpose() ? AX.transpose() : exact_product(X, p.A);
    const DdMat F = exact_product(X, p.B) + DdMat(p.S);
    const DdMat FRF = exact_product(F, solve_symmetric(DdMat(p.R), F.transpose()));
    return (DdMat(p.Q) + AX + XA - FRF).value();
  }
  const DdMat XA = exact_product(X, p.A), XB = exact_product(X, p.B);
  const DdMat F = exact_product(At, XB) + DdMat(p.S);
  const DdMat W = DdMat(p.R) + exact_product(Mat(p.B.transpose()), XB);
  const DdMat FWF = exact_product(F, solve_symmetric(W, F.transpose()));
  return (exact_product(At, XA) - DdMat(X) - FWF + DdMat(p.Q)).value();
}

}  // namespace flexarm::riccati_detail
