#include "flexarm/model/beam_modes.hpp"

#include <array>
#include <cmath>
#include <string>

#include <Eigen/SVD>
#include <fmt/format.h>

#include "flexarm/core/error.hpp"
#include "flexarm/core/quadrature.hpp"

namespace flexarm {
namespace {

// Boundary-condition matrix in the basis (sin z, cos z, e^{-z}, e^{z-x}); rows 3 and 4 scaled by
// 1/(1 + jr x^3) and 1/(1 + mu x) so that every entry stays O(1).
Eigen::Matrix4d bc_matrix(double x, double mu, double jr) {
  const double s = std::sin(x), c = std::cos(x), E = std::exp(-x);
  const double jx3 = jr * x * x * x, mux = mu * x;
  Eigen::Matrix4d m;
  m.row(0) << 0.0, 1.0, 1.0, E;        // phi(0) = 0
  m.row(1) << 1.0, 0.0, -1.0, E;       // phi_z(0) = 0
  // phi_zz(x) - jr x^3 phi_z(x) = 0
  m.row(2) << -s - jx3 * c, -c + jx3 * s, E + jx3 * E, 1.0 - jx3;
  // phi_zzz(x) + mu x phi(x) = 0
  m.row(3) << -c + mux * s, s + mux * c, -E + mux * E, 1.0 + mux;
  m.row(2) /= (1.0 + jx3);
  m.row(3) /= (1.0 + mux);
  return m;
}

// d^k/dz^k of the four basis functions at z (x = beta l enters the last one).
std::array<double, 4> basis(double z, double x, int k) {
  const double s = std::sin(z), c = std::cos(z), em = std::exp(-z), ep = std::exp(z - x);
  switch (k) {
    case 0: return {s, c, em, ep};
    case 1: return {c, -s, -em, ep};
    case 2: return {-s, -c, em, ep};
    default: return {-c, s, -em, ep};
  }
}

double refine_root(double lo, double hi, double mu, double jr) {
  double flo = clamped_mass_frequency_determinant(lo, mu, jr);
  for (int it = 0; it < 200 && hi - lo > 4.0 * std::numeric_limits<double>::epsilon() * hi; ++it) {
    const double mid = 0.5 * (lo + hi);
    const double fm = clamped_mass_frequency_determinant(mid, mu, jr);
    if (fm == 0.0) return mid;
    if ((fm < 0.0) == (flo < 0.0)) {
      lo = mid;
      flo = fm;
    } else {
      hi = mid;
    }
  }
  return 0.5 * (lo + hi);
}

}  // namespace

double clamped_mass_frequency_determinant(double x, double mu, double jr) {
  return bc_matrix(x, mu, jr).determinant();
}

double BeamModes::shape(int j, double x, int order) const {
  FLEXARM_CHECK(j >= 0 && j < count() && order >= 0 && order <= 3, "bad mode shape request");
  const double l = spec.length, bl = beta_l[static_cast<size_t>(j)], beta = bl / l;
  const auto b = basis(beta * x, bl, order);
  double v = 0.0;
  for (int i = 0; i < 4; ++i) v += coeffs(i, j) * b[static_cast<size_t>(i)];
  return v * std::pow(beta, order);
}

BeamModes compute_clamped_mass_modes(const BeamSpec& spec) {
  auto positive = [](double v, const char* what) {
    if (!(std::isfinite(v) && v > 0.0))
      throw InputError(fmt::format("beam modes: {} must be positive and finite, got {}", what, v));
  };
  positive(spec.length, "length");
  positive(spec.mass_per_length, "mass_per_length");
  positive(spec.EI, "EI");
  if (!(std::isfinite(spec.tip_mass) && spec.tip_mass >= 0.0))
    throw InputError(fmt::format("beam modes: tip mass must be >= 0, got {}", spec.tip_mass));
  if (!(std::isfinite(spec.tip_inertia) && spec.tip_inertia >= 0.0))
    throw InputError(fmt::format("beam modes: tip inertia must be >= 0, got {}", spec.tip_inertia));
  if (spec.modes < 1) throw InputError(fmt::format("beam modes: modes must be >= 1, got {}", spec.modes));

  const double l = spec.length, rho = spec.mass_per_length;
  const double mu = spec.tip_mass / (rho * l);
  const double jr = spec.tip_inertia / (rho * l * l * l);

  BeamModes out;
  out.spec = spec;
  out.modal_mass = rho * l;

  // Scan for sign changes. Consecutive roots are at least ~pi/2 apart for any tip body (they interlace
  // with those of the clamped-free and clamped-clamped beams), so a step of <= 0.02 cannot skip one.
  double x = 1e-4;
  double f = clamped_mass_frequency_determinant(x, mu, jr);
  while (static_cast<int>(out.beta_l.size()) < spec.modes) {
    const double step = std::min(0.02, 0.05 * x);
    const double xn = x + step;
    const double fn = clamped_mass_frequency_determinant(xn, mu, jr);
    if (fn == 0.0 || (fn < 0.0) != (f < 0.0)) out.beta_l.push_back(fn == 0.0 ? xn : refine_root(x, xn, mu, jr));
    x = xn;
    f = fn;
    FLEXARM_CHECK(x < 200.0, "clamped-mass frequency scan found too few roots");
  }

  const int n = spec.modes;
  const QuadratureRule rule = composite_gauss_legendre(0.0, l, 16, 20);
  out.coeffs.resize(4, n);
  out.omega.resize(static_cast<size_t>(n));
  out.freq_hz.resize(static_cast<size_t>(n));
  for (int j = 0; j < n; ++j) {
    const double bl = out.beta_l[static_cast<size_t>(j)];
    // Null vector of the boundary-condition matrix: right singular vector of the smallest singular value.
    Eigen::JacobiSVD<Eigen::Matrix4d> svd(bc_matrix(bl, mu, jr), Eigen::ComputeFullV);
    const auto& sv = svd.singularValues();
    FLEXARM_CHECK(sv(3) <= 1e-8 * sv(0), fmt::format("root {} of the frequency equation is not a root", bl));
    out.coeffs.col(j) = svd.matrixV().col(3);
    const double beta = bl / l;
    out.omega[static_cast<size_t>(j)] = beta * beta * std::sqrt(spec.EI / rho);
    out.freq_hz[static_cast<size_t>(j)] = out.omega[static_cast<size_t>(j)] / (2.0 * M_PI);
  }
  // Normalise: int rho phi^2 + M phi(l)^2 + J phi'(l)^2 = rho l, phi''(0) > 0.
  for (int j = 0; j < n; ++j) {
    double norm2 = 0.0;
    for (size_t k = 0; k < rule.nodes.size(); ++k) {
      const double p = out.shape(j, rule.nodes[k]);
      norm2 += rule.weights[k] * rho * p * p;
    }
    const double pt = out.shape(j, l), dpt = out.shape(j, l, 1);
    norm2 += spec.tip_mass * pt * pt + spec.tip_inertia * dpt * dpt;
    double scale = std::sqrt(out.modal_mass / norm2);
    if (out.shape(j, 0.0, 2) < 0.0) scale = -scale;
    out.coeffs.col(j) *= scale;
  }
  out.phi_tip.resize(n);
  out.dphi_tip.resize(n);
  out.ddphi_root.resize(n);
  out.int_rho_phi = Vec::Zero(n);
  out.int_rho_x_phi = Vec::Zero(n);
  out.int_rho_phi_phi = Mat::Zero(n, n);
  std::vector<double> values(static_cast<size_t>(n));
  for (size_t k = 0; k < rule.nodes.size(); ++k) {
    const double xk = rule.nodes[k], w = rule.weights[k] * rho;
    for (int j = 0; j < n; ++j) values[static_cast<size_t>(j)] = out.shape(j, xk);
    for (int j = 0; j < n; ++j) {
      const double pj = values[static_cast<size_t>(j)];
      out.int_rho_phi(j) += w * pj;
      out.int_rho_x_phi(j) += w * xk * pj;
      for (int i = 0; i < n; ++i) out.int_rho_phi_phi(i, j) += w * values[static_cast<size_t>(i)] * pj;
    }
  }
  for (int j = 0; j < n; ++j) {
    out.phi_tip(j) = out.shape(j, l);
    out.dphi_tip(j) = out.shape(j, l, 1);
    out.ddphi_root(j) = out.shape(j, 0.0, 2);
  }
  return out;
}

}  // namespace flexarm
