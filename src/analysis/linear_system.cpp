#include "flexarm/analysis/linear_system.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <fmt/format.h>

#include "flexarm/core/error.hpp"

namespace flexarm {

StateSpace StateSpace::subsystem(const std::vector<int>& in, const std::vector<int>& out) const {
  StateSpace s;
  s.A = A;
  s.T = T;
  s.states = states;
  s.B.resize(A.rows(), static_cast<Eigen::Index>(in.size()));
  s.C.resize(static_cast<Eigen::Index>(out.size()), A.cols());
  s.D.resize(static_cast<Eigen::Index>(out.size()), static_cast<Eigen::Index>(in.size()));
  for (size_t j = 0; j < in.size(); ++j) {
    s.B.col(static_cast<Eigen::Index>(j)) = B.col(in[j]);
    if (!inputs.empty()) s.inputs.push_back(inputs[static_cast<size_t>(in[j])]);
  }
  for (size_t i = 0; i < out.size(); ++i) {
    s.C.row(static_cast<Eigen::Index>(i)) = C.row(out[i]);
    if (!outputs.empty()) s.outputs.push_back(outputs[static_cast<size_t>(out[i])]);
    for (size_t j = 0; j < in.size(); ++j) s.D(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) = D(out[i], in[j]);
  }
  return s;
}

std::vector<Root> roots_of(const std::vector<Complex>& values, double T) {
  // Rounding leaves ~1e-12 |s|max on the exact zeros of an undamped or rigid-body mode (a defective zero
  // eigenvalue splits into ±√eps): parts below 1e-9 of the largest |s| are zero.
  double scale = 0.0;
  for (const Complex& v : values) scale = std::max(scale, std::abs(T > 0 ? std::log(v) / T : v));
  std::vector<Root> r;
  for (const Complex& v : values) {
    Root x;
    Complex s = T > 0 ? std::log(v) / T : v;
    s = Complex(std::abs(s.real()) < 1e-9 * scale ? 0.0 : s.real(), std::abs(s.imag()) < 1e-9 * scale ? 0.0 : s.imag());
    x.s = s;
    x.value = T > 0 ? std::exp(s * T) : s;
    const double w = std::abs(x.s);
    x.freq_hz = w / (2 * M_PI);
    x.damping = w > 0 ? 0.0 - x.s.real() / w : std::nan("");
    r.push_back(x);
  }
  std::sort(r.begin(), r.end(), [](const Root& a, const Root& b) {
    return a.freq_hz != b.freq_hz ? a.freq_hz < b.freq_hz : a.s.imag() < b.s.imag();
  });
  return r;
}

std::vector<Root> poles(const StateSpace& sys) {
  const Eigen::VectorXcd ev = sys.A.eigenvalues();
  return roots_of({ev.data(), ev.data() + ev.size()}, sys.T);
}

std::vector<Complex> transmission_zeros(const StateSpace& sys) {
  if (sys.ny() != sys.nu())
    throw InputError(fmt::format("transmission zeros need a square system; this one has {} outputs and {} inputs",
                                 sys.ny(), sys.nu()));
  const int n = sys.nx(), m = sys.nu();
  Mat P(n + m, n + m), E = Mat::Zero(n + m, n + m);
  P << sys.A, sys.B, sys.C, sys.D;
  E.topLeftCorner(n, n).setIdentity();
  Eigen::GeneralizedEigenSolver<Mat> qz(P, E, false);
  std::vector<Complex> z;
  const auto alpha = qz.alphas();
  const auto beta = qz.betas();
  for (Eigen::Index i = 0; i < alpha.size(); ++i) {
    if (std::abs(beta(i)) <= 1e-10 * std::abs(alpha(i))) continue;  // infinite
    z.push_back(alpha(i) / beta(i));
  }
  return z;
}

namespace {

/// Diagonal similarity S (powers of 2) balancing the row and column norms of A (Parlett & Reinsch
/// 1969, as LAPACK's dgebal without the permutation): an arm's A mixes ω² ~ 1e5 with 1, and the PBH
/// measures of a balanced realisation are of order 1 for every mode that is reachable at all.
Vec balancing(const Mat& A) {
  const auto n = A.rows();
  Vec d = Vec::Ones(n);
  Mat M = A;
  for (bool changed = true; changed;) {
    changed = false;
    for (Eigen::Index i = 0; i < n; ++i) {
      const double c = M.col(i).norm(), r = M.row(i).norm();
      if (c == 0 || r == 0) continue;
      double f = 1.0;
      double cc = c, rr = r;
      while (cc < rr / 2) cc *= 2, rr /= 2, f *= 2;
      while (cc >= rr * 2) cc /= 2, rr *= 2, f /= 2;
      if ((cc * cc + rr * rr) < 0.95 * (c * c + r * r)) {
        changed = true;
        d(i) *= f;
        M.row(i) /= f;
        M.col(i) *= f;
      }
    }
  }
  return d;
}

}  // namespace

std::vector<PbhTest> pbh_tests(const StateSpace& raw) {
  // PBH ranks are invariant under a similarity; the measures are taken on the balanced realisation.
  const Vec d = balancing(raw.A);
  StateSpace sys = raw;
  sys.A = d.cwiseInverse().asDiagonal() * raw.A * d.asDiagonal();
  sys.B = d.cwiseInverse().asDiagonal() * raw.B;
  sys.C = raw.C * d.asDiagonal();
  const int n = sys.nx();
  Mat AB(n, n + sys.nu()), AC(n + sys.ny(), n);
  AB << sys.A, sys.B;
  AC << sys.A, sys.C;
  const double sAB = std::max(Eigen::JacobiSVD<Mat>(AB).singularValues()(0), std::numeric_limits<double>::min());
  const double sAC = std::max(Eigen::JacobiSVD<Mat>(AC).singularValues()(0), std::numeric_limits<double>::min());
  std::vector<PbhTest> out;
  for (const Root& p : poles(raw)) {
    const CMat L = p.value * CMat::Identity(n, n) - sys.A.cast<Complex>();
    CMat c(n, n + sys.nu()), o(n + sys.ny(), n);
    c << L, -sys.B.cast<Complex>();
    o << L, sys.C.cast<Complex>();
    PbhTest t;
    t.pole = p.value;
    const auto sc = Eigen::JacobiSVD<CMat>(c).singularValues();
    const auto so = Eigen::JacobiSVD<CMat>(o).singularValues();
    t.controllability = sc(sc.size() - 1) / sAB;
    t.observability = so(so.size() - 1) / sAC;
    out.push_back(t);
  }
  return out;
}

CMat frequency_response(const StateSpace& sys, double omega) {
  const Complex s = sys.discrete() ? std::exp(Complex(0.0, omega * sys.T)) : Complex(0.0, omega);
  const CMat M = s * CMat::Identity(sys.nx(), sys.nx()) - sys.A.cast<Complex>();
  return sys.C.cast<Complex>() * M.partialPivLu().solve(sys.B.cast<Complex>()) + sys.D.cast<Complex>();
}

std::vector<double> log_frequencies(double lo, double hi, int n) {
  FLEXARM_CHECK(lo > 0 && hi > lo && n >= 2, "log_frequencies: need 0 < lo < hi and n >= 2");
  std::vector<double> w(static_cast<size_t>(n));
  for (int k = 0; k < n; ++k) w[static_cast<size_t>(k)] = lo * std::pow(hi / lo, static_cast<double>(k) / (n - 1));
  return w;
}

std::pair<double, double> frequency_range(const StateSpace& sys, const std::vector<Complex>& zeros) {
  double lo = std::numeric_limits<double>::infinity(), hi = 0.0;
  auto take = [&](const std::vector<Root>& r) {
    for (const Root& x : r) {
      const double w = std::abs(x.s);
      if (w > 1e-9) {
        lo = std::min(lo, w);
        hi = std::max(hi, w);
      }
    }
  };
  take(poles(sys));
  take(roots_of(zeros, sys.T));
  if (!std::isfinite(lo)) lo = hi = 1.0;  // only rigid-body poles: around 1 rad/s
  lo /= 10;
  hi *= 10;
  if (sys.discrete()) {
    hi = M_PI / sys.T;
    lo = std::min(lo, hi / 1e3);
  }
  return {lo, hi};
}

}  // namespace flexarm
