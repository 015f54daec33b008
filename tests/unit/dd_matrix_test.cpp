// core/dd_matrix (error-free matrix products, double-double sums and solves) and the certified Riccati
// residual built on it, against __float128 evaluations (113-bit significand: a product of two doubles is
// exact in it, a sum of k of them rounds at 2^-113).
#include "flexarm/core/dd_matrix.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "flexarm/riccati/riccati.hpp"

namespace flexarm {
namespace {

using Quad = __float128;

struct QuadMat {
  Eigen::Index r, c;
  std::vector<Quad> v;
  QuadMat(Eigen::Index rows, Eigen::Index cols) : r(rows), c(cols), v(static_cast<size_t>(rows * cols), 0) {}
  explicit QuadMat(const Mat& m) : QuadMat(m.rows(), m.cols()) {
    for (Eigen::Index j = 0; j < c; ++j)
      for (Eigen::Index i = 0; i < r; ++i) (*this)(i, j) = m(i, j);
  }
  Quad& operator()(Eigen::Index i, Eigen::Index j) { return v[static_cast<size_t>(i + j * r)]; }
  Quad operator()(Eigen::Index i, Eigen::Index j) const { return v[static_cast<size_t>(i + j * r)]; }
};

QuadMat product(const QuadMat& a, const QuadMat& b) {
  QuadMat p(a.r, b.c);
  for (Eigen::Index j = 0; j < b.c; ++j)
    for (Eigen::Index k = 0; k < a.c; ++k)
      for (Eigen::Index i = 0; i < a.r; ++i) p(i, j) += a(i, k) * b(k, j);
  return p;
}

/// Entries of both signs spread over 2^-20 … 2^20: the splitting must follow each row's and column's scale.
Mat wide_random(std::mt19937& g, Eigen::Index r, Eigen::Index c) {
  std::normal_distribution<double> d;
  std::uniform_int_distribution<int> e(-20, 20);
  Mat m(r, c);
  for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = std::ldexp(d(g), e(g));
  return m;
}

/// max over entries of |computed - exact| / (k max_l |A_il| max_l |B_lj|): the splitting's bound is
/// relative to each row's and column's largest entry (what it drops is below 2^-(3 (53 - beta)) of them).
double worst_relative_error(const Mat& A, const Mat& B, const DdMat& P) {
  const QuadMat exact = product(QuadMat(A), QuadMat(B));
  const Mat scale = static_cast<double>(A.cols()) * A.cwiseAbs().rowwise().maxCoeff() *
                    B.cwiseAbs().colwise().maxCoeff();
  double worst = 0;
  for (Eigen::Index j = 0; j < B.cols(); ++j)
    for (Eigen::Index i = 0; i < A.rows(); ++i) {
      const Quad got = static_cast<Quad>(P.hi(i, j)) + static_cast<Quad>(P.lo(i, j));
      const Quad err = got > exact(i, j) ? got - exact(i, j) : exact(i, j) - got;
      worst = std::max(worst, static_cast<double>(err) / scale(i, j));
    }
  return worst;
}

TEST(DdMatrix, ExactProductIsAccurateToTwoToTheMinus64OfTheTermsAtEverySize) {
  std::mt19937 g(7);
  for (const auto& [r, k, c] : std::vector<std::array<int, 3>>{{1, 1, 1}, {3, 5, 4}, {12, 12, 12}, {60, 200, 10},
                                                                 {200, 200, 200}}) {
    SCOPED_TRACE(testing::Message() << r << "x" << k << "x" << c);
    const Mat A = wide_random(g, r, k), B = wide_random(g, k, c);
    const DdMat P = exact_product(A, B);
    const double dd = worst_relative_error(A, B, P), plain = worst_relative_error(A, B, DdMat(Mat(A * B)));
    EXPECT_LE(dd, std::ldexp(1.0, -64));
    // The double product of the same matrices, judged the same way: what the splitting buys.
    if (k > 1) {
      EXPECT_LE(dd, plain * std::ldexp(1.0, -8)) << "double product: " << plain;
    }
  }
}

TEST(DdMatrix, ACancellationThatDoubleLosesEntirelyIsExact) {
  // [1e16, 1, -1e16] . [1, 1, 1] = 1; in double 1e16 + 1 rounds to 1e16 and the sum is 0.
  Mat a(1, 3), b(3, 1);
  a << 1e16, 1.0, -1e16;
  b << 1.0, 1.0, 1.0;
  EXPECT_EQ((a * b)(0, 0), 0.0);
  const DdMat p = exact_product(a, b);
  EXPECT_EQ(p.hi(0, 0) + p.lo(0, 0), 1.0);
}

TEST(DdMatrix, SumsKeepTheLowPartsAndTheSolveHasADoubleDoubleResidual) {
  const DdMat one(Mat::Constant(1, 1, 1.0)), tiny(Mat::Constant(1, 1, 1e-20));
  const DdMat s = one + tiny - one;
  EXPECT_DOUBLE_EQ(s.value()(0, 0), 1e-20);  // double alone gives 0
  // A 4 x 4 Hilbert matrix (condition 1.6e4) and a random right-hand side: W V - F at the products' 2^-66.
  Mat W(4, 4);
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) W(i, j) = 1.0 / (i + j + 1);
  std::mt19937 g(3);
  std::normal_distribution<double> d;
  const Mat F = Mat::NullaryExpr(4, 3, [&] { return d(g); });
  const DdMat V = solve_symmetric(DdMat(W), DdMat(F));
  QuadMat Vq(4, 3);
  for (int j = 0; j < 3; ++j)
    for (int i = 0; i < 4; ++i) Vq(i, j) = static_cast<Quad>(V.hi(i, j)) + static_cast<Quad>(V.lo(i, j));
  const QuadMat WV = product(QuadMat(W), Vq);
  // Normwise: || W V - F || / (||W|| ||V||), refined against the plain double solve.
  const Mat V1 = W.ldlt().solve(F);
  const QuadMat WV1 = product(QuadMat(W), QuadMat(V1));
  double refined = 0, plain = 0;
  for (int j = 0; j < 3; ++j)
    for (int i = 0; i < 4; ++i) {
      refined += std::pow(static_cast<double>(WV(i, j) - F(i, j)), 2);
      plain += std::pow(static_cast<double>(WV1(i, j) - F(i, j)), 2);
    }
  const double scale = W.norm() * V1.norm();
  EXPECT_LE(std::sqrt(refined) / scale, std::ldexp(1.0, -70)) << "plain " << std::sqrt(plain) / scale;
  EXPECT_GE(std::sqrt(plain) / scale, 1e-18);  // the unrefined solve's residual, for scale
}

/// Res(X) in __float128 for a continuous or discrete problem (R = I here, so no solve is needed).
double quad_residual_norm(const RiccatiProblem& p, const Mat& X) {
  const QuadMat A(p.A), B(p.B), Q(p.Q), Xq(X);
  QuadMat At(A.c, A.r), Bt(B.c, B.r);
  for (Eigen::Index i = 0; i < A.r; ++i)
    for (Eigen::Index j = 0; j < A.c; ++j) At(j, i) = A(i, j);
  for (Eigen::Index i = 0; i < B.r; ++i)
    for (Eigen::Index j = 0; j < B.c; ++j) Bt(j, i) = B(i, j);
  const auto n = A.r;
  QuadMat res(n, n);
  if (p.domain == TimeDomain::kContinuous) {
    const QuadMat AX = product(At, Xq), XA = product(Xq, A), F = product(Xq, B), FF = product(F, product(Bt, Xq));
    for (Eigen::Index j = 0; j < n; ++j)
      for (Eigen::Index i = 0; i < n; ++i) res(i, j) = Q(i, j) + AX(i, j) + XA(i, j) - FF(i, j);
  } else {
    EXPECT_EQ(p.B.cols(), 1);  // W = 1 + B^T X B is a scalar: F W^-1 F^T without a solve
    const QuadMat AXA = product(At, product(Xq, A)), F = product(At, product(Xq, B)), W = product(Bt, product(Xq, B));
    const Quad w = 1 + W(0, 0);
    for (Eigen::Index j = 0; j < n; ++j)
      for (Eigen::Index i = 0; i < n; ++i) res(i, j) = AXA(i, j) - Xq(i, j) - F(i, 0) * F(j, 0) / w + Q(i, j);
  }
  Quad s = 0;
  for (const Quad v : res.v) s += v * v;
  return std::sqrt(static_cast<double>(s)) / X.norm();
}

TEST(DdMatrix, TheCertifiedRiccatiResidualAgreesWithAQuadPrecisionEvaluation) {
  std::mt19937 g(11);
  std::normal_distribution<double> d;
  for (const auto domain : {TimeDomain::kContinuous, TimeDomain::kDiscrete})
    for (const int n : {4, 12, 40}) {
      SCOPED_TRACE(testing::Message() << (domain == TimeDomain::kContinuous ? "CARE" : "DARE") << " n = " << n);
      RiccatiProblem p;
      p.domain = domain;
      p.A = Mat::NullaryExpr(n, n, [&] { return d(g); }) / (domain == TimeDomain::kDiscrete ? std::sqrt(n) : 1.0);
      p.B = Mat::NullaryExpr(n, domain == TimeDomain::kDiscrete ? 1 : 3, [&] { return d(g); });
      p.Q = Mat::Identity(n, n);
      p.R = Mat::Identity(p.B.cols(), p.B.cols());
      const RiccatiResult r = solve_riccati(p);
      ASSERT_TRUE(r.ok()) << r.message;
      const double exact = quad_residual_norm(p, r.X);
      EXPECT_GT(exact, 0.0);
      EXPECT_NEAR(riccati_residual(p, r.X), exact, 1e-3 * exact);
      EXPECT_NEAR(r.residual_rel, exact, 1e-3 * exact);
    }
}

}  // namespace
}  // namespace flexarm
