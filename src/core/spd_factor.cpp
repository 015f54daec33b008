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

// The Cholesky factor A = L Lᵀ and its two triangular solves with the size a compile-time constant, so
// that the compiler unrolls them. Eigen's LLT, even of a fixed-size matrix, runs its generic column loop
// and triangular-solve kernel. Measured for the paper arm's 6 × 6 B, factor and one solve
// (bench_dynamics BM_SpdFactor*, medians of 7): Eigen's dynamic LLT 207 ns; through this class Eigen's
// fixed-size LLT took 204 ns (136 ns called directly, without the class's virtual call and copies), this
// 161 ns; the whole right-hand side (BM_ForwardDynamics/2) 541 ns with the dynamic LLT, ≈ 490 ns with the
// fixed-size one, 412 ns with this. In `flexarm simulate --controller rl_modal` the fixed-size LLT's solve
// alone was 14 % of the run. The textbook algorithm (Golub & Van Loan, Alg. 4.2.1: inner products
// accumulated left to right, the reciprocal of each diagonal kept); tested against Eigen's LLT for every
// size (tests/unit/arm_model_test.cpp). A NaN is not positive definite.
template <int N>
struct FixedFactor final : SpdFactor::Impl {
  double L[N][N]{};  // lower triangle; L[j][j] holds 1 / l_jj
  std::unique_ptr<SpdFactor::Impl> clone() const override { return std::make_unique<FixedFactor>(*this); }
  bool compute(const Eigen::Ref<const Mat>& A) override {
    for (int j = 0; j < N; ++j) {
      double d = A(j, j);
      for (int k = 0; k < j; ++k) d -= L[j][k] * L[j][k];
      if (!(d > 0.0)) return false;  // also NaN
      const double inv = 1.0 / std::sqrt(d);
      L[j][j] = inv;
      for (int i = j + 1; i < N; ++i) {
        double v = A(i, j);
        for (int k = 0; k < j; ++k) v -= L[i][k] * L[j][k];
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
        y[i] = v * L[i][i];
      }
      for (int i = N - 1; i >= 0; --i) {  // Lᵀ x = y
        double v = y[i];
        for (int k = i + 1; k < N; ++k) v -= L[k][i] * y[k];
        y[i] = v * L[i][i];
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
