#include "flexarm/analysis/frf.hpp"

#include <cmath>
#include <complex>
#include <limits>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <fmt/format.h>
#include <unsupported/Eigen/FFT>

#include "flexarm/core/error.hpp"

namespace flexarm {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// The largest power of two (at least 16) giving 16 half-overlapped segments: N >= 8.5 L.
long default_segment(long samples) {
  long L = 16;
  while (2.0 * static_cast<double>(L) * 8.5 <= static_cast<double>(samples)) L *= 2;
  return std::min(L, samples);
}

Vec window_of(FrfWindow w, long L) {
  Vec out(L);
  for (long i = 0; i < L; ++i)
    out(i) = w == FrfWindow::kHann ? 0.5 - 0.5 * std::cos(2 * kPi * static_cast<double>(i) / static_cast<double>(L)) : 1.0;
  return out;
}

}  // namespace

const char* to_string(FrfMethod m) { return m == FrfMethod::kEtfe ? "etfe" : "welch"; }
const char* to_string(FrfWindow w) { return w == FrfWindow::kRectangular ? "rectangular" : "hann"; }

bool parse_frf_method(const std::string& name, FrfMethod& out) {
  if (name != "welch" && name != "etfe") return false;
  out = name == "etfe" ? FrfMethod::kEtfe : FrfMethod::kWelch;
  return true;
}

bool parse_frf_window(const std::string& name, FrfWindow& out) {
  if (name != "hann" && name != "rectangular") return false;
  out = name == "rectangular" ? FrfWindow::kRectangular : FrfWindow::kHann;
  return true;
}

std::string FrfOptions::invalid_reason(long samples, int inputs) const {
  if (!(overlap >= 0 && overlap < 1)) return fmt::format("overlap: {} must be in [0, 1)", overlap);
  if (!(confidence_z > 0 && std::isfinite(confidence_z))) return fmt::format("confidence: z = {} must be > 0", confidence_z);
  if (method == FrfMethod::kEtfe) return samples >= 4 ? "" : fmt::format("segment: {} samples are too few (at least 4)", samples);
  const long L = segment > 0 ? segment : default_segment(samples);
  if (segment < 0) return fmt::format("segment: {} samples must be > 0 (0: chosen)", segment);
  if (L < 4 || L > samples)
    return fmt::format("segment: {} samples must be from 4 to the record's {} samples", L, samples);
  const long hop = std::max<long>(1, static_cast<long>(std::floor(static_cast<double>(L) * (1 - overlap))));
  const long n = (samples - L) / hop + 1;
  if (n < inputs + 1)
    return fmt::format("segment: {} samples give {} segment(s) of the record's {}: at least {} are needed for {} input(s) "
                       "(S_uu must be invertible and the coherence below 1); shorten the segment",
                       L, n, samples, inputs + 1, inputs);
  return {};
}

FrfEstimate estimate_frf(const Mat& u, const Mat& y, double dt, const FrfOptions& o) {
  const long N = u.rows();
  const int nu = static_cast<int>(u.cols()), ny = static_cast<int>(y.cols());
  if (y.rows() != N || nu < 1 || ny < 1)
    throw InputError(fmt::format("frf: inputs {} x {} and outputs {} x {} must have the same samples, at least one each",
                                 u.rows(), u.cols(), y.rows(), y.cols()));
  if (!(dt > 0 && std::isfinite(dt))) throw InputError(fmt::format("frf: the sample time {} must be > 0", dt));
  if (auto why = o.invalid_reason(N, nu); !why.empty()) throw InputError("frf: " + why);
  FrfEstimate est;
  est.dt = dt;
  est.confidence_z = o.confidence_z;
  const long L = o.method == FrfMethod::kEtfe ? N : (o.segment > 0 ? o.segment : default_segment(N));
  const long hop = o.method == FrfMethod::kEtfe
                       ? N
                       : std::max<long>(1, static_cast<long>(std::floor(static_cast<double>(L) * (1 - o.overlap))));
  est.segment = L;
  const long nf = L / 2;
  const Vec w = window_of(o.window, L);
  std::vector<CMat> Suu(static_cast<size_t>(nf), CMat::Zero(nu, nu)), Syu(static_cast<size_t>(nf), CMat::Zero(ny, nu));
  Mat Syy = Mat::Zero(nf, ny);
  Eigen::FFT<double> fft;
  std::vector<double> buf(static_cast<size_t>(L));
  std::vector<std::complex<double>> spec;
  std::vector<std::vector<std::complex<double>>> U(static_cast<size_t>(nu)), Y(static_cast<size_t>(ny));
  auto transform = [&](const Mat& data, int col, long start, std::vector<std::complex<double>>& out) {
    const double mean = data.col(col).segment(start, L).mean();
    for (long i = 0; i < L; ++i) buf[static_cast<size_t>(i)] = w(i) * (data(start + i, col) - mean);
    fft.fwd(out, buf);
  };
  for (long start = 0; start + L <= N; start += hop) {
    ++est.segments;
    for (int j = 0; j < nu; ++j) transform(u, j, start, U[static_cast<size_t>(j)]);
    for (int i = 0; i < ny; ++i) transform(y, i, start, Y[static_cast<size_t>(i)]);
    for (long k = 1; k <= nf; ++k) {
      const auto kk = static_cast<size_t>(k);
      auto& suu = Suu[kk - 1];
      auto& syu = Syu[kk - 1];
      for (int a = 0; a < nu; ++a) {
        for (int b = 0; b < nu; ++b) suu(a, b) += U[static_cast<size_t>(a)][kk] * std::conj(U[static_cast<size_t>(b)][kk]);
        for (int i = 0; i < ny; ++i) syu(i, a) += Y[static_cast<size_t>(i)][kk] * std::conj(U[static_cast<size_t>(a)][kk]);
      }
      for (int i = 0; i < ny; ++i) Syy(k - 1, i) += std::norm(Y[static_cast<size_t>(i)][kk]);
    }
  }
  const bool averaged = o.method == FrfMethod::kWelch;
  est.coherence = Mat::Constant(nf, ny, kNaN);
  est.relative_error.assign(static_cast<size_t>(nf), Mat::Constant(ny, nu, kNaN));
  // An input excites a frequency when its power there is above 1e-10 of its largest (a multisine's
  // lines, a PRBS's nulls): H is estimated for the inputs that excite it, NaN for the others.
  Vec peak = Vec::Zero(nu);
  for (const auto& suu : Suu)
    for (int j = 0; j < nu; ++j) peak(j) = std::max(peak(j), suu(j, j).real());
  for (long k = 1; k <= nf; ++k) {
    const auto& suu = Suu[static_cast<size_t>(k - 1)];
    const auto& syu = Syu[static_cast<size_t>(k - 1)];
    est.frequency_hz.push_back(static_cast<double>(k) / (static_cast<double>(L) * dt));
    CMat Hk = CMat::Constant(ny, nu, Complex(kNaN, kNaN));
    std::vector<int> on;
    for (int j = 0; j < nu; ++j)
      if (suu(j, j).real() > 1e-10 * peak(j)) on.push_back(j);
    const auto ne = static_cast<Eigen::Index>(on.size());
    CMat see(ne, ne), sye(ny, ne);
    for (Eigen::Index a = 0; a < ne; ++a) {
      for (Eigen::Index b = 0; b < ne; ++b) see(a, b) = suu(on[static_cast<size_t>(a)], on[static_cast<size_t>(b)]);
      sye.col(a) = syu.col(on[static_cast<size_t>(a)]);
    }
    // Inputs that excite it but together are not independent — one segment, one a delayed copy of the
    // other, or one a feedback of the outputs the other drives (a closed loop excited at one input): no
    // estimate when the smallest eigenvalue of their correlation matrix is below 0.1 of the largest (two
    // inputs: their mutual coherence above 0.67), where the leakage of a segment is amplified into H.
    bool solvable = ne > 0;
    if (solvable) {
      const Eigen::VectorXd d = see.diagonal().real().cwiseSqrt().cwiseInverse();
      const CMat normal = d.asDiagonal() * see * d.asDiagonal();
      const Eigen::VectorXd ev = Eigen::SelfAdjointEigenSolver<CMat>(normal).eigenvalues();
      solvable = ev.minCoeff() > 0.1 * ev.maxCoeff();
    }
    if (!solvable) {
      est.H.push_back(Hk);
      continue;
    }
    const Eigen::LDLT<CMat> factor(see);
    const CMat He = factor.solve(sye.adjoint()).adjoint();  // S_ye S_ee^-1 (S_ee Hermitian)
    for (Eigen::Index a = 0; a < ne; ++a) Hk.col(on[static_cast<size_t>(a)]) = He.col(a);
    est.H.push_back(Hk);
    if (!averaged) continue;
    const CMat see_inv = factor.solve(CMat::Identity(ne, ne));
    const double dof = static_cast<double>(est.segments - ne + 1);
    for (int i = 0; i < ny; ++i) {
      const double explained = (He.row(i) * sye.row(i).adjoint())(0).real();
      const double g2 = Syy(k - 1, i) > 0 ? std::min(1.0, std::max(0.0, explained / Syy(k - 1, i))) : kNaN;
      est.coherence(k - 1, i) = g2;
      const double residual = std::max(0.0, Syy(k - 1, i) - explained);  // S_nn,i (sums over segments)
      for (Eigen::Index a = 0; a < ne; ++a) {
        const double mag2 = std::norm(He(i, a));
        est.relative_error[static_cast<size_t>(k - 1)](i, on[static_cast<size_t>(a)]) =
            mag2 > 0 && dof > 0 ? std::sqrt(residual * see_inv(a, a).real() / (2.0 * dof * mag2)) : kNaN;
      }
    }
  }
  return est;
}

double magnitude_db(Complex h) { return 20.0 * std::log10(std::abs(h)); }

double phase_deg(Complex h) {
  const double p = std::arg(h) * 180.0 / kPi;
  return p <= -180.0 ? p + 360.0 : p;
}

}  // namespace flexarm
