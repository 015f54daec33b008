#pragma once
/// @file The inertia matrix and bias forces of model/arm_dynamics.hpp for any scalar type (Ceres Jets:
/// the grey-box identification differentiates the simulated outputs with respect to the parameters and
/// the initial states exactly). The same formulas as the double versions (docs/MODEL.md); a test
/// checks that both agree to rounding. Allocation-free code stays in arm_dynamics.cpp for the simulator.
#include <cmath>

#include <Eigen/Core>

#include "flexarm/model/arm_model.hpp"

namespace flexarm {

template <class T>
using VecT = Eigen::Matrix<T, Eigen::Dynamic, 1>;
template <class T>
using MatT = Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic>;

/// B(q) += weight · (B_const + Σ α_m(q) S_m) for one set of inertia terms.
template <class T, class W>
void add_mass_matrix(const InertiaTerms& terms, const VecT<T>& q, const W& weight, MatT<T>& B) {
  using std::cos;
  using std::sin;
  const T c = cos(q(1)), s = sin(q(1));
  const auto n = q.size();
  for (Eigen::Index i = 0; i < n; ++i)
    for (Eigen::Index j = 0; j < n; ++j) B(i, j) += weight * terms.B_const(i, j);
  for (const auto& m : terms.terms) {
    T lin_c = T(m.a_c), lin_s = T(m.a_s);
    for (Eigen::Index k = 0; k < n; ++k) {
      lin_c += m.b_c(k) * q(k);
      lin_s += m.b_s(k) * q(k);
    }
    const T alpha = weight * (c * lin_c + s * lin_s);
    for (Eigen::Index i = 0; i < n; ++i)
      for (Eigen::Index j = 0; j < n; ++j)
        if (m.S(i, j) != 0.0) B(i, j) += alpha * m.S(i, j);
  }
}

/// h(q, qd) += weight · Σ_m [(∇α_m·qd) S_m qd − ½ (qdᵀ S_m qd) ∇α_m] (the Christoffel form).
template <class T, class W>
void add_bias_forces(const InertiaTerms& terms, const VecT<T>& q, const VecT<T>& qd, const W& weight, VecT<T>& h) {
  using std::cos;
  using std::sin;
  const T c = cos(q(1)), s = sin(q(1));
  const auto n = q.size();
  VecT<T> g(n);
  for (const auto& m : terms.terms) {
    T lin_c = T(m.a_c), lin_s = T(m.a_s), xq = T(0.0), yq = T(0.0);
    for (Eigen::Index k = 0; k < n; ++k) {
      lin_c += m.b_c(k) * q(k);
      lin_s += m.b_s(k) * q(k);
      xq += m.x(k) * qd(k);
      yq += m.y(k) * qd(k);
    }
    for (Eigen::Index k = 0; k < n; ++k) g(k) = c * m.b_c(k) + s * m.b_s(k);
    g(1) += -s * lin_c + c * lin_s;
    T gq = T(0.0);
    for (Eigen::Index k = 0; k < n; ++k) gq += g(k) * qd(k);
    const T a = weight * gq * yq, b = weight * gq * xq, d = weight * xq * yq;
    for (Eigen::Index k = 0; k < n; ++k) h(k) += a * m.x(k) + b * m.y(k) - d * g(k);
  }
}

}  // namespace flexarm
