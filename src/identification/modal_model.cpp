#include "flexarm/identification/modal_model.hpp"

#include <algorithm>
#include <cmath>
#include <complex>

#include <Eigen/Eigenvalues>
#include <fmt/format.h>

namespace flexarm {
namespace {

double logit(double p) { return std::log(p / (1.0 - p)); }

}  // namespace

StateSpaceModel modal_to_state_space(const ModalLayout& L, const Vec& th) {
  const int N = L.modes, m = L.inputs, p = L.outputs, n = 2 * N;
  StateSpaceModel md;
  md.A = Mat::Zero(n, n);
  md.B = Mat::Zero(n, m);
  md.C = Mat::Zero(p, n);
  for (int k = 0; k < N; ++k) {
    const int o = k * L.per_mode();
    const double r = modal_radius(th(o)), a = modal_angle(th(o + 1));
    md.A.block(2 * k, 2 * k, 2, 2) << r * std::cos(a), -r * std::sin(a), r * std::sin(a), r * std::cos(a);
    md.B(2 * k, 0) = 1.0;
    for (int j = 1; j < m; ++j) {
      md.B(2 * k, j) = th(o + 2 + 2 * (j - 1));
      md.B(2 * k + 1, j) = th(o + 3 + 2 * (j - 1));
    }
    const int oc = o + 2 + 2 * (m - 1);
    for (int c = 0; c < 2; ++c)
      for (int i = 0; i < p; ++i) md.C(i, 2 * k + c) = th(oc + c * p + i);
  }
  md.D = Eigen::Map<const Mat>(th.data() + L.d_offset(), p, m);
  md.x0 = th.segment(L.x0_offset(), n);
  return md;
}

Vec state_space_to_modal(const ModalLayout& L, const StateSpaceModel& md, std::vector<std::string>& notes) {
  const int N = L.modes, m = L.inputs, p = L.outputs, n = 2 * N;
  const Eigen::EigenSolver<Mat> es(md.A);
  // One representative per pole pair (imag > 0), by increasing angle; real poles paired up.
  std::vector<std::pair<std::complex<double>, Eigen::VectorXcd>> pairs;
  std::vector<int> real_idx;
  for (int i = 0; i < n; ++i) {
    const auto l = es.eigenvalues()(i);
    if (l.imag() > 1e-12 * std::max(1.0, std::abs(l))) pairs.emplace_back(l, es.eigenvectors().col(i));
    else if (std::abs(l.imag()) <= 1e-12 * std::max(1.0, std::abs(l))) real_idx.push_back(i);
  }
  std::sort(pairs.begin(), pairs.end(), [](const auto& a, const auto& b) { return std::arg(a.first) < std::arg(b.first); });
  Mat T(n, n);
  Vec rs(N), angles(N);
  int k = 0;
  for (const auto& [l, v] : pairs) {
    T.col(2 * k) = v.real();
    T.col(2 * k + 1) = -v.imag();
    rs(k) = std::abs(l);
    angles(k) = std::arg(l);
    ++k;
  }
  for (size_t i = 0; i + 1 < real_idx.size() && k < N; i += 2, ++k) {
    const double l1 = es.eigenvalues()(real_idx[i]).real(), l2 = es.eigenvalues()(real_idx[i + 1]).real();
    notes.push_back(fmt::format("the subspace model has real poles {:.4g}, {:.4g}: started as a pole pair of modulus "
                                "{:.4g} at angle 0.05 rad (the modal model has complex pairs only)",
                                l1, l2, std::sqrt(std::abs(l1 * l2))));
    T.col(2 * k) = es.eigenvectors().col(real_idx[i]).real();
    T.col(2 * k + 1) = es.eigenvectors().col(real_idx[i + 1]).real();
    rs(k) = std::sqrt(std::abs(l1 * l2));
    angles(k) = 0.05;
  }
  Vec th = Vec::Zero(L.size());
  Mat Bm = Mat::Zero(n, m), Cm = Mat::Zero(p, n);
  Vec x0m = Vec::Zero(n);
  const Eigen::FullPivLU<Mat> lu(T);
  const bool basis_ok = k == N && lu.isInvertible();
  if (basis_ok) {
    Bm = lu.solve(md.B);
    Cm = md.C * T;
    x0m = lu.solve(md.x0);
  } else {
    notes.push_back("the subspace model's modes could not be put in block form: started from default modes");
    for (int j = 0; j < N; ++j) {
      rs(j) = 0.95;
      angles(j) = M_PI * (j + 1) / (N + 2);
    }
  }
  for (int j = 0; j < N; ++j) {
    double r = rs(j), a = angles(j);
    if (!(r < kModalRadiusMax)) {
      notes.push_back(fmt::format("mode {}: subspace pole modulus {:.6g} >= 1, started at 0.999", j + 1, r));
      r = 0.999;
    }
    r = std::max(r, 1e-3);
    a = std::clamp(a, 1e-4, M_PI - 1e-4);
    // Residue normalisation: G = [c -d; d c] with G e1 = B_k(:, 0) commutes with A_k.
    Mat Bk = Bm.middleRows(2 * j, 2), Ck = Cm.middleCols(2 * j, 2);
    Vec x0k = x0m.segment(2 * j, 2);
    const double c = Bk(0, 0), d = Bk(1, 0);
    if (std::hypot(c, d) > 1e-12 * std::max(1.0, Bk.norm())) {
      Mat2 G;
      G << c, -d, d, c;
      Bk = G.inverse() * Bk;
      Ck = Ck * G;
      x0k = G.inverse() * x0k;
    } else {
      notes.push_back(fmt::format("mode {} is not excited by input 1 in the subspace model", j + 1));
      Bk.col(0) << 1.0, 0.0;
    }
    const int o = j * L.per_mode();
    th(o) = logit(r / kModalRadiusMax);
    th(o + 1) = logit(a / M_PI);
    for (int q = 1; q < m; ++q) {
      th(o + 2 + 2 * (q - 1)) = Bk(0, q);
      th(o + 3 + 2 * (q - 1)) = Bk(1, q);
    }
    const int oc = o + 2 + 2 * (m - 1);
    for (int cc = 0; cc < 2; ++cc)
      for (int i = 0; i < p; ++i) th(oc + cc * p + i) = Ck(i, cc);
    th.segment(L.x0_offset() + 2 * j, 2) = x0k;
  }
  th.segment(L.d_offset(), p * m) = Eigen::Map<const Vec>(md.D.data(), p * m);
  return th;
}

std::string modal_parameter_name(const ModalLayout& L, int i) {
  if (i >= L.x0_offset()) return fmt::format("x0[{}]", i - L.x0_offset());
  if (i >= L.d_offset()) return fmt::format("D[{}][{}]", (i - L.d_offset()) % L.outputs, (i - L.d_offset()) / L.outputs);
  const int k = i / L.per_mode(), o = i % L.per_mode();
  if (o == 0) return fmt::format("mode{}.rho", k + 1);
  if (o == 1) return fmt::format("mode{}.phi", k + 1);
  const int nb = 2 * (L.inputs - 1);
  if (o - 2 < nb) return fmt::format("mode{}.B[{}][{}]", k + 1, (o - 2) % 2, (o - 2) / 2 + 1);
  const int c = o - 2 - nb;
  return fmt::format("mode{}.C[{}][{}]", k + 1, c % L.outputs, c / L.outputs);
}

double modal_frequency(const Vec& th, const ModalLayout& L, int k) {
  return modal_angle(th(k * L.per_mode() + 1)) / (2 * M_PI);
}

double modal_damping(const Vec& th, const ModalLayout& L, int k) {
  const double r = modal_radius(th(k * L.per_mode())), a = modal_angle(th(k * L.per_mode() + 1));
  const double lr = std::log(r);
  return -lr / std::sqrt(lr * lr + a * a);
}

}  // namespace flexarm
