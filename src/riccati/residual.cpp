// The Riccati residual Res(X) of a normalized() problem in double-double (core/dd_matrix's error-free
// products), rounded to double: what certifies a solution and drives its refinement.
//   continuous: Res = Q + A^T X + X A - F R^-1 F^T,            F = X B + S
//   discrete:   Res = A^T X A - X - F W^-1 F^T + Q,            F = A^T X B + S, W = R + B^T X B
#include <Eigen/Cholesky>

#include "flexarm/core/dd_matrix.hpp"
#include "riccati/riccati_internal.hpp"

namespace flexarm::riccati_detail {

namespace {

template <class M>
Mat residual_in(const RiccatiProblem& p, const Mat& Xd) {
  using Dd = BasicDdMat<M>;
  const M A = p.A, At = p.A.transpose(), B = p.B, Q = p.Q, R = p.R, S = p.S, X = Xd;
  if (is_continuous(p)) {
    const Dd AX = exact_product(At, X);
    const Dd XA = Xd == Xd.transpose() ? AX.transpose() : exact_product(X, A);
    const Dd XB = exact_product(X, B);
    const Dd F = S.isZero(0.0) ? XB : XB + Dd(S);
    const Dd FRF = exact_product(F, solve_symmetric(Dd(R), F.transpose()));
    return (Dd(Q) + AX + XA - FRF).value();
  }
  const Dd XA = exact_product(X, A), XB = exact_product(X, B);
  const Dd AXB = exact_product(At, XB);
  const Dd F = S.isZero(0.0) ? AXB : AXB + Dd(S);
  const Dd W = Dd(R) + exact_product(M(B.transpose()), XB);
  const Dd FWF = exact_product(F, solve_symmetric(W, F.transpose()));
  return (exact_product(At, XA) - Dd(X) - FWF + Dd(Q)).value();
}

}  // namespace

Mat residual_matrix(const RiccatiProblem& p, const Mat& X) {
  const auto fits = [](Eigen::Index k) { return k <= SmallDdStorage::MaxRowsAtCompileTime; };
  return fits(p.A.rows()) && fits(p.B.cols()) ? residual_in<SmallDdStorage>(p, X) : residual_in<Mat>(p, X);
}

}  // namespace flexarm::riccati_detail
