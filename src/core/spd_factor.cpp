#include "flexarm/core/spd_factor.hpp"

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

// Eigen's LLT of a compile-time size (its dynamic-size factor and solves dispatch through kernels made
// for large matrices). Measured for the paper arm's 6 × 6 B, factor and one solve (bench_dynamics
// BM_SpdFactor*): dynamic LLT 239 ns, fixed-size 156 ns; a hand-unrolled textbook Cholesky was tried and
// gave 147 ns (the dependency chain of six square roots and divisions is most of it), not worth a
// replacement of Eigen's. Eigen reports a NaN on the diagonal as a success: it is checked here.
template <int N>
struct FixedFactor final : SpdFactor::Impl {
  using M = Eigen::Matrix<double, N, N>;
  using V = Eigen::Matrix<double, N, 1>;
  Eigen::LLT<M> llt;
  std::unique_ptr<SpdFactor::Impl> clone() const override { return std::make_unique<FixedFactor>(*this); }
  bool compute(const Eigen::Ref<const Mat>& A) override {
    const M a = A;
    llt.compute(a);
    return llt.info() == Eigen::Success && llt.matrixLLT().diagonal().allFinite();
  }
  void solve(Eigen::Ref<Mat> x) const override {
    for (Eigen::Index j = 0; j < x.cols(); ++j) {
      V v = x.col(j);
      llt.solveInPlace(v);
      x.col(j) = v;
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
