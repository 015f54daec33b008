#include "flexarm/analysis/feedback_loop.hpp"

#include <cmath>

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <Eigen/SVD>
#include <fmt/format.h>

#include "flexarm/core/error.hpp"

namespace flexarm {
namespace {

/// The largest singular value, from the largest eigenvalue of Mᴴ M (small matrices: 10x cheaper than an SVD,
/// and the largest is well conditioned).
double sigma_max(const CMat& M) {
  const CMat G = M.adjoint() * M;
  return std::sqrt(std::max(0.0, Eigen::SelfAdjointEigenSolver<CMat>(G, Eigen::EigenvaluesOnly).eigenvalues().maxCoeff()));
}

/// Golden-section minimum of a unimodal f on [a, b].
template <class F>
double golden_min(F f, double a, double b, int iterations = 60) {
  const double r = 0.5 * (std::sqrt(5.0) - 1.0);
  double c = b - r * (b - a), d = a + r * (b - a), fc = f(c), fd = f(d);
  for (int i = 0; i < iterations; ++i) {
    if (fc < fd) {
      b = d;
      d = c;
      fd = fc;
      c = b - r * (b - a);
      fc = f(c);
    } else {
      a = c;
      c = d;
      fc = fd;
      d = a + r * (b - a);
      fd = f(d);
    }
  }
  return std::min(fc, fd);
}

/// The loop broken at channel `k` of the plant inputs (at_input) or outputs, the others closed: the
/// injected signal enters channel k, the loop returns minus what channel k would carry.
StateSpace broken(const StateSpace& P, const StateSpace& K, int k, bool at_input) {
  const auto nx = P.A.rows(), nc = K.A.rows();
  StateSpace L;
  L.T = P.T;
  L.A.resize(nx + nc, nx + nc);
  L.B = Mat::Zero(nx + nc, 1);
  L.C = Mat::Zero(1, nx + nc);
  L.D = Mat::Zero(1, 1);
  if (at_input) {
    // u_o = Ck_o ξ + Dk_o C x (o != k), u_k = v; returns −(Ck_k ξ + Dk_k C x).
    Mat Bo = P.B;
    Bo.col(k).setZero();
    L.A << P.A + Bo * K.D * P.C, Bo * K.C, K.B * P.C, K.A;
    L.B.topRows(nx) = P.B.col(k);
    L.C << -K.D.row(k) * P.C, -K.C.row(k);
  } else {
    // y_o = C_o x (o != k), y_k = v; returns −C_k x.
    Mat Co = P.C;
    Co.row(k).setZero();
    L.A << P.A + P.B * K.D * Co, P.B * K.C, K.B * Co, K.A;
    L.B.topRows(nx) = P.B * K.D.col(k);
    L.B.bottomRows(nc) = K.B.col(k);
    L.C.leftCols(nx) = -P.C.row(k);
  }
  return L;
}

MimoMargin mimo_margin(const StateSpace& P, const StateSpace& K, bool at_inputs, bool stable, int points) {
  MimoMargin m;
  const double hi = M_PI / P.T;
  const double lo = frequency_range(P).first;
  const std::vector<double> w = log_frequencies(std::min(lo, hi / 1e4), hi, points);
  double worst_mu = 0.0;
  m.peak_S = m.peak_T = 0.0;
  Eigen::VectorXd logd;  // the scaling of the last frequency starts the next
  for (const double x : w) {
    const CMat S = at_inputs ? input_sensitivity(P, K, x) : output_sensitivity(P, K, x);
    const CMat I = CMat::Identity(S.rows(), S.cols());
    const double s = sigma_max(S), t = sigma_max(I - S);
    if (s > m.peak_S) {
      m.peak_S = s;
      m.omega_S = x;
    }
    if (t > m.peak_T) {
      m.peak_T = t;
      m.omega_T = x;
    }
    const double mu = mu_upper_bound(S - 0.5 * I, &logd);
    if (mu > worst_mu) {
      worst_mu = mu;
      m.omega = x;
    }
  }
  if (!stable) return m;  // alpha 0: no margin of an unstable loop
  m.alpha = 1.0 / worst_mu;
  if (m.alpha < 2.0) {
    m.gain_low = (2 - m.alpha) / (2 + m.alpha);
    m.gain_high = (2 + m.alpha) / (2 - m.alpha);
  } else {
    m.gain_low = 0.0;
    m.gain_high = INFINITY;
  }
  m.phase_deg = 2 * std::atan(m.alpha / 2) * 180.0 / M_PI;
  return m;
}

}  // namespace

double mu_upper_bound(const CMat& M, Eigen::VectorXd* start) {
  const auto n = M.rows();
  if (n <= 1) return n == 1 ? std::abs(M(0, 0)) : 0.0;
  Eigen::VectorXd logd = start && start->size() == n ? *start : Eigen::VectorXd::Zero(n);
  const double width = start && start->size() == n ? 4.0 : 12.0;
  auto value = [&](const Eigen::VectorXd& ld) {
    const Eigen::VectorXd d = ld.array().exp();
    return sigma_max(d.asDiagonal() * M * d.cwiseInverse().asDiagonal());
  };
  double best = value(logd);
  for (int sweep = 0; sweep < 20; ++sweep) {
    const double before = best;
    for (Eigen::Index i = 1; i < n; ++i) {  // d_0 = 1: the scale is free
      Eigen::VectorXd trial = logd;
      double arg_best = logd(i);
      auto f = [&](double v) {
        trial(i) = v;
        const double s = value(trial);
        if (s < best) {
          best = s;
          arg_best = v;
        }
        return s;
      };
      golden_min(f, logd(i) - width, logd(i) + width, 45);
      logd(i) = arg_best;
    }
    if (before - best <= 1e-7 * before) break;
  }
  if (start) *start = logd;
  return best;
}

Mat closed_loop_matrix(const StateSpace& P, const StateSpace& K) {
  const auto nx = P.A.rows(), nc = K.A.rows();
  Mat A(nx + nc, nx + nc);
  A << P.A + P.B * K.D * P.C, P.B * K.C, K.B * P.C, K.A;
  return A;
}

CMat input_sensitivity(const StateSpace& P, const StateSpace& K, double omega) {
  const CMat KP = frequency_response(K, omega) * frequency_response(P, omega);
  return (CMat::Identity(KP.rows(), KP.cols()) - KP).inverse();
}

CMat output_sensitivity(const StateSpace& P, const StateSpace& K, double omega) {
  const CMat PK = frequency_response(P, omega) * frequency_response(K, omega);
  return (CMat::Identity(PK.rows(), PK.cols()) - PK).inverse();
}

FeedbackAnalysis analyse_feedback(const StateSpace& P, const StateSpace& K, bool output_loops, int points) {
  if (!P.discrete() || !K.discrete() || std::abs(P.T - K.T) > 1e-12 * P.T)
    throw InputError(fmt::format("feedback analysis: plant and compensator must be sampled at one period (got {} and {} s)",
                                 P.T, K.T));
  if (K.nu() != P.ny() || K.ny() != P.nu() || P.D.cwiseAbs().maxCoeff() > 0)
    throw InputError(fmt::format("feedback analysis: a plant {} x {} (no feedthrough) needs a compensator {} x {}, got {} x {}",
                                 P.ny(), P.nu(), P.nu(), P.ny(), K.ny(), K.nu()));
  FeedbackAnalysis a;
  a.closed = closed_loop_matrix(P, K);
  const Eigen::VectorXcd ev = a.closed.eigenvalues();
  a.spectral_radius = ev.cwiseAbs().maxCoeff();
  for (int i = 0; i < P.nu(); ++i) {
    a.input_loops.push_back(broken(P, K, i, true));
    a.input_margins.push_back(loop_margins(a.input_loops.back(), points));
  }
  if (output_loops)
    for (int j = 0; j < P.ny(); ++j) {
      a.output_loops.push_back(broken(P, K, j, false));
      a.output_margins.push_back(loop_margins(a.output_loops.back(), points));
    }
  a.inputs = mimo_margin(P, K, true, a.stable(), points / 4);
  if (output_loops) a.outputs = mimo_margin(P, K, false, a.stable(), points / 4);
  return a;
}

}  // namespace flexarm
