#include "flexarm/learning/linear_plant.hpp"

#include <cmath>

#include <fmt/format.h>
#include <unsupported/Eigen/MatrixFunctions>

#include "flexarm/core/error.hpp"
#include "solvers/cvode_integrator.hpp"

namespace flexarm {

const char* to_string(Exploration::Kind k) {
  switch (k) {
    case Exploration::Kind::kNone: return "none";
    case Exploration::Kind::kGaussian: return "gaussian";
    case Exploration::Kind::kMultiSine: return "multisine";
  }
  return "?";
}

LinearPlant::LinearPlant(bool continuous, Mat A, Mat B, double discount_rate, Exploration exploration,
                         std::uint64_t seed)
    : continuous_(continuous), A_(std::move(A)), B_(std::move(B)), alpha_(discount_rate),
      exploration_(exploration), rng_(seed) {
  FLEXARM_CHECK(A_.rows() == A_.cols() && B_.rows() == A_.rows(), "plant dimensions");
  if (exploration_.kind == Exploration::Kind::kMultiSine) {
    std::uniform_real_distribution<double> u(-exploration_.max_frequency, exploration_.max_frequency);
    frequencies_.resize(m(), exploration_.sines);
    for (int j = 0; j < m(); ++j)
      for (int i = 0; i < exploration_.sines; ++i) frequencies_(j, i) = u(rng_);
  }
}

LinearPlant::~LinearPlant() = default;

Vec LinearPlant::step(const Vec& x, const Vec& u) const { return A_ * x + B_ * u; }

Vec LinearPlant::next_exploration() {
  Vec e = Vec::Zero(m());
  switch (exploration_.kind) {
    case Exploration::Kind::kNone: break;
    case Exploration::Kind::kGaussian:
      for (int j = 0; j < m(); ++j) e(j) = exploration_.amplitude * normal_(rng_);
      break;
    case Exploration::Kind::kMultiSine:
      for (int j = 0; j < m(); ++j) e(j) = exploration_.amplitude * frequencies_.row(j).unaryExpr([&](double w) {
        return std::sin(w * t_);
      }).sum();
      break;
  }
  t_ += dt_;  // discrete time: one sample
  return e;
}

Vec LinearPlant::random_state(double scale) {
  Vec x(n());
  for (int i = 0; i < n(); ++i) x(i) = scale * normal_(rng_);
  return x;
}

IntervalData LinearPlant::interval(const Vec& x, const Mat& K, double T) {
  FLEXARM_CHECK(continuous_, "interval() on a discrete-time plant");
  if (exploration_.kind == Exploration::Kind::kMultiSine) return integrated_interval(x, K, T);
  return exact_interval(x, K, T, exploration_.kind == Exploration::Kind::kGaussian);
}

IntervalData LinearPlant::interval_without_exploration(const Vec& x, const Mat& K, double T) {
  FLEXARM_CHECK(continuous_, "interval() on a discrete-time plant");
  return exact_interval(x, K, T, false);
}

// Van Loan: for xi' = G xi, int_0^h xi xi^T = F22^T F12 with exp([[-G, xi0 xi0^T], [0, G^T]] h).
IntervalData LinearPlant::exact_interval(const Vec& x, const Mat& K, double T, bool explore) {
  const int nn = n(), mm = m(), d = nn + mm;
  const int steps = explore ? std::max(1, exploration_.substeps) : 1;
  const double h = T / steps;
  Mat G = Mat::Zero(d, d);
  G.topLeftCorner(nn, nn) = A_ - B_ * K;
  G.topRightCorner(nn, mm) = B_;
  G -= 0.5 * alpha_ * Mat::Identity(d, d);
  IntervalData out;
  out.x0 = x;
  out.Ixx = Mat::Zero(nn, nn);
  Mat Ixe = Mat::Zero(nn, mm);
  Vec xs = x;  // weighted state at the start of the sub-step, relative to the interval start
  Mat C = Mat::Zero(2 * d, 2 * d);
  C.topLeftCorner(d, d) = -G * h;
  C.bottomRightCorner(d, d) = G.transpose() * h;
  for (int j = 0; j < steps; ++j) {
    // The weighted [x~; e~] at the sub-step start obeys xi' = G xi until the next sub-step.
    Vec xi(d);
    xi.head(nn) = xs;
    xi.tail(mm).setZero();
    if (explore) {
      const double w = std::exp(-0.5 * alpha_ * j * h);
      for (int k = 0; k < mm; ++k) xi(nn + k) = w * exploration_.amplitude * normal_(rng_);
    }
    C.topRightCorner(d, d) = xi * xi.transpose() * h;
    const Mat E = C.exp();
    const Mat Phi = E.bottomRightCorner(d, d).transpose();  // e^{G h}
    const Mat I = Phi * E.topRightCorner(d, d);
    out.Ixx += I.topLeftCorner(nn, nn);
    Ixe += I.topRightCorner(nn, mm);
    xs = (Phi * xi).head(nn);
  }
  out.x1 = xs;
  out.x_end = xs * std::exp(0.5 * alpha_ * T);
  out.Ixx = 0.5 * (out.Ixx + out.Ixx.transpose());
  out.Ixu = -out.Ixx * K.transpose() + Ixe;
  t_ += T;
  return out;
}

namespace {

// x' = A x + B u, u = -K x + e(t); and the weighted integrals of x x^T and x u^T.
class IntervalOde final : public solvers::OdeSystem {
 public:
  IntervalOde(const Mat& A, const Mat& B, const Mat& K, double alpha, double t0, double amplitude,
              const Mat& freq)
      : A_(A), B_(B), K_(K), alpha_(alpha), t0_(t0), amp_(amplitude), freq_(freq) {}
  int rhs(double t, const double* y, double* ydot) override {
    const int n = static_cast<int>(A_.rows()), m = static_cast<int>(B_.cols());
    Eigen::Map<const Vec> x(y, n);
    Vec u = -K_ * x;
    for (int j = 0; j < m; ++j)
      for (Eigen::Index i = 0; i < freq_.cols(); ++i) u(j) += amp_ * std::sin(freq_(j, i) * t);
    Eigen::Map<Vec>(ydot, n) = A_ * x + B_ * u;
    const double w = std::exp(-alpha_ * (t - t0_));
    Eigen::Map<Mat>(ydot + n, n, n) = w * x * x.transpose();
    Eigen::Map<Mat>(ydot + n + n * n, n, m) = w * x * u.transpose();
    return 0;
  }
  int jacobian(double, const double*, double*) override { return -1; }
  bool has_jacobian() const override { return false; }

 private:
  const Mat &A_, &B_, &K_;
  double alpha_, t0_, amp_;
  const Mat& freq_;
};

}  // namespace

IntervalData LinearPlant::integrated_interval(const Vec& x, const Mat& K, double T) {
  const int nn = n(), mm = m(), dim = nn + nn * nn + nn * mm;
  IntervalOde ode(A_, B_, K, alpha_, t_, exploration_.amplitude, frequencies_);
  solvers::CvodeOptions o;
  o.bdf = false;
  o.rtol = 1e-12;
  o.atol = 1e-14 * std::max(1.0, x.squaredNorm());
  o.warm_restart = false;
  solvers::CvodeIntegrator cv(ode, dim, o);
  Vec y = Vec::Zero(dim);
  y.head(nn) = x;
  IntervalData out;
  out.x0 = x;
  auto st = cv.reinit(t_, y);
  double t = t_;
  if (st.ok()) st = cv.advance(t_ + T, t_ + T, t, y);
  if (!st.ok()) {
    out.error = fmt::format("CVODE failed on the interval starting at t = {} s: {} {}", t_, st.name, st.message);
    return out;
  }
  out.x_end = y.head(nn);
  out.x1 = std::exp(-0.5 * alpha_ * T) * out.x_end;
  out.Ixx = Eigen::Map<const Mat>(y.data() + nn, nn, nn);
  out.Ixx = 0.5 * (out.Ixx + out.Ixx.transpose());
  out.Ixu = Eigen::Map<const Mat>(y.data() + nn + nn * nn, nn, mm);
  t_ += T;
  return out;
}

}  // namespace flexarm
