// Double-double matrices: Ozaki's error-free splitting for the product, TwoSum for the sums
// (include/flexarm/core/dd_matrix.hpp says why and how accurate).
#include "flexarm/core/dd_matrix.hpp"

#include <cmath>

#include <Eigen/Cholesky>

namespace flexarm {

namespace {

/// hi + lo + t with TwoSum on hi (Knuth's, no branch: the loop vectorises), element by element.
void accumulate(Mat& hi, Mat& lo, const Mat& t) {
  double* h = hi.data();
  double* l = lo.data();
  const double* x = t.data();
  for (Eigen::Index i = 0, n = hi.size(); i < n; ++i) {
    const double s = h[i] + x[i], bb = s - h[i];
    l[i] += (h[i] - (s - bb)) + (x[i] - bb);
    h[i] = s;
  }
}

/// (hi, lo) renormalised so that lo is the rounding error of hi (FastTwoSum: |hi| >= |lo|).
void renormalise(Mat& hi, Mat& lo) {
  double* h = hi.data();
  double* l = lo.data();
  for (Eigen::Index i = 0, n = hi.size(); i < n; ++i) {
    const double s = h[i] + l[i];
    l[i] -= s - h[i];
    h[i] = s;
  }
}

/// beta = ceil((53 + log2 k) / 2): slices of 53 - beta bits whose products summed over k terms stay exact.
int split_bits(Eigen::Index k) {
  return static_cast<int>(std::ceil((53.0 + std::log2(static_cast<double>(std::max<Eigen::Index>(k, 1)))) / 2.0));
}

/// 2^(e + beta) with e the exponent of mu (mu < 2^e), 0 for a zero (or non-finite) mu.
double slice_shift(double mu, int beta) {
  if (!(mu > 0) || !std::isfinite(mu)) return 0.0;
  int e = 0;
  std::frexp(mu, &e);
  return std::ldexp(1.0, e + beta);
}

/// The leading slice of each row (by_rows) or column of M: the bits from 2^e down to 2^(e - (53 - beta)),
/// e the exponent of the row's (column's) largest entry, as fl(fl(m + sigma) - sigma) with
/// sigma = 2^(e + beta): exact, and at most 53 - beta significant bits on a common scale per row (column).
/// ((m + sigma) - sigma is not simplified to m: IEEE arithmetic, no -ffast-math, no x87 excess precision.)
Mat leading_slice(const Mat& M, int beta, bool by_rows) {
  Mat out(M.rows(), M.cols());
  if (by_rows) {
    for (Eigen::Index i = 0; i < M.rows(); ++i) {
      const double sigma = slice_shift(M.row(i).cwiseAbs().maxCoeff(), beta);
      for (Eigen::Index j = 0; j < M.cols(); ++j) out(i, j) = (M(i, j) + sigma) - sigma;
    }
  } else {
    for (Eigen::Index j = 0; j < M.cols(); ++j) {
      const double sigma = slice_shift(M.col(j).cwiseAbs().maxCoeff(), beta);
      for (Eigen::Index i = 0; i < M.rows(); ++i) out(i, j) = (M(i, j) + sigma) - sigma;
    }
  }
  return out;
}

}  // namespace

DdMat operator+(const DdMat& a, const DdMat& b) {
  DdMat s(a.hi, a.lo + b.lo);
  accumulate(s.hi, s.lo, b.hi);
  renormalise(s.hi, s.lo);
  return s;
}

DdMat operator-(const DdMat& a, const DdMat& b) { return a + DdMat(-b.hi, -b.lo); }

DdMat exact_product(const Mat& A, const Mat& B) {
  const int beta = split_bits(A.cols());
  const Mat A1 = leading_slice(A, beta, true), B1 = leading_slice(B, beta, false);
  // A B = A1 B1 + A1 (B - B1) + (A - A1) B: the first exact, the other two are 2^-(53 - beta) of it, so
  // their rounding in double is 2^-(106 - beta) of A B's terms.
  DdMat P(Mat(A1 * B1), Mat::Zero(A.rows(), B.cols()));
  Mat t = A1 * (B - B1);
  accumulate(P.hi, P.lo, t);
  t.noalias() = (A - A1) * B;
  accumulate(P.hi, P.lo, t);
  renormalise(P.hi, P.lo);
  return P;
}

DdMat exact_product(const Mat& A, const DdMat& B) {
  DdMat P = exact_product(A, B.hi);
  P.lo.noalias() += A * B.lo;
  return P;
}

DdMat exact_product(const DdMat& A, const DdMat& B) {
  DdMat P = exact_product(A.hi, B.hi);
  P.lo.noalias() += A.hi * B.lo;
  P.lo.noalias() += A.lo * B.hi;
  return P;
}

DdMat solve_symmetric(const DdMat& W, const DdMat& F) {
  const Eigen::LDLT<Mat> f(W.hi);
  const Mat V1 = f.solve(F.hi);
  DdMat WV = exact_product(W.hi, V1);
  WV.lo.noalias() += W.lo * V1;
  const DdMat r = F - WV;
  return {V1, f.solve(r.value())};
}

}  // namespace flexarm
