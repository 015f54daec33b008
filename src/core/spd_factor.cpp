#include "flexarm/core/spd_factor.hpp"

#include <cmath>

#include <Eigen/Cholesky>

#include "flexarm/core/error.hpp"

namespace flexarm {

struct SpdFactor::Impl {
  virtual ~Impl() = default;
  virtual std::unique_ptr<Impl> clone() const = 0;
  virtual bool compute(const Eigen::Ref<const Mat>& A) = 0;
  virtual void solve(Eigen::Ref<Mat> x) const = 0;
};

namespace {

// The square-root-free Cholesky factor A = L D Lᵀ (L unit lower triangular) and its solves with the size a
// compile-time constant, so that the compiler unrolls them (Eigen's LLT, even of a fixed-size matrix, runs
// its generic column loop and triangular-solve kernel). Without square roots a column's pivot waits for a
// division only. Golub & Van Loan's Alg. 4.1.2 (inner products accumulated left to right through
// w_k = l_jk d_k, the reciprocal of each pivot kept); tested against Eigen's LLT for every size
// (tests/unit/arm_model_test.cpp), timed by bench_dynamics BM_SpdFactor* (docs/MODEL.md). A NaN is not
// positive definite.
template <int N>
struct FixedFactor final : SpdFactor::Impl {
  double L[N][N]{};  // strictly lower triangle of the unit L
  double inv_d[N]{};  // 1 / d_j
  std::unique_ptr<SpdFactor::Impl> clone() const override { return std::make_unique<FixedFactor>(*this); }
  bool compute(const Eigen::Ref<const Mat>& A) override {
    double d[N], w[N] = {};  // w_k = l_jk d_k for the current column j
    for (int j = 0; j < N; ++j) {
      double dj = A(j, j);
      for (int k = 0; k < j; ++k) {
        w[k] = L[j][k] * d[k];
        dj -= L[j][k] * w[k];
      }
      if (!(dj > 0.0)) return false;  // also NaN
      d[j] = dj;
      const double inv = 1.0 / dj;
      inv_d[j] = inv;
      for (int i = j + 1; i < N; ++i) {
        double v = A(i, j);
        for (int k = 0; k < j; ++k) v -= L[i][k] * w[k];
        L[i][j] = v * inv;
      }
    }
    return true;  // a NaN or an infinity below the diagonal reaches a later pivot, which refuses it
  }
  void solve(Eigen::Ref<Mat> x) const override {
    for (Eigen::Index c = 0; c < x.cols(); ++c) {
      double y[N];
      for (int i = 0; i < N; ++i) {  // L y = b
        double v = x(i, c);
        for (int k = 0; k < i; ++k) v -= L[i][k] * y[k];
        y[i] = v;
      }
      for (int i = 0; i < N; ++i) y[i] *= inv_d[i];  // D z = y
      for (int i = N - 1; i >= 0; --i) {  // Lᵀ x = z
        double v = y[i];
        for (int k = i + 1; k < N; ++k) v -= L[k][i] * y[k];
        y[i] = v;
      }
      for (int i = 0; i < N; ++i) x(i, c) = y[i];
    }
  }
};

struct DynamicFactor final : SpdFactor::Impl {
  explicit DynamicFactor(int n) : llt(n) {}
  Eigen::LLT<Mat> llt;
  std::unique_ptr<SpdFactor::Impl> clone() const override { return std::make_unique<DynamicFactor>(*this); }
  bool compute(const Eigen::Ref<const Mat>& A) override {
    llt.compute(A);
    return llt.info() == Eigen::Success && llt.matrixLLT().diagonal().allFinite();
  }
  void solve(Eigen::Ref<Mat> x) const override { llt.solveInPlace(x); }
};

template <int N>
std::unique_ptr<SpdFactor::Impl> make_fixed(int n) {
  if constexpr (N > SpdFactor::kMaxFixed) {
    return std::make_unique<DynamicFactor>(n);
  } else {
    if (n == N) return std::make_unique<FixedFactor<N>>();
    return make_fixed<N + 1>(n);
  }
}

}  // namespace

SpdFactor::SpdFactor(int n) : n_(n), impl_(n > 0 ? make_fixed<1>(n) : nullptr) {}
SpdFactor::SpdFactor(const SpdFactor& o) : n_(o.n_), impl_(o.impl_ ? o.impl_->clone() : nullptr) {}
SpdFactor& SpdFactor::operator=(const SpdFactor& o) {
  if (this != &o) {
    n_ = o.n_;
    impl_ = o.impl_ ? o.impl_->clone() : nullptr;
  }
  return *this;
}
SpdFactor::SpdFactor(SpdFactor&&) noexcept = default;
SpdFactor& SpdFactor::operator=(SpdFactor&&) noexcept = default;
SpdFactor::~SpdFactor() = default;

bool SpdFactor::compute(const Eigen::Ref<const Mat>& A) {
  FLEXARM_CHECK(A.rows() == n_ && A.cols() == n_ && impl_, "SpdFactor: matrix size");
  return impl_->compute(A);
}

void SpdFactor::solve_in_place(Eigen::Ref<Mat> x) const {
  FLEXARM_CHECK(x.rows() == n_ && impl_, "SpdFactor: right-hand side size");
  impl_->solve(x);
}

}  // namespace flexarm
