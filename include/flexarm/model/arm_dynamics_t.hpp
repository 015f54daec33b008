#pragma once
/// @file The inertia matrix B(q) and the bias forces h(q, qd) for any scalar type: double (the simulator,
/// through model/arm_dynamics.hpp) and Ceres Jets (the grey-box identification differentiates the
/// simulated outputs with respect to the parameters and the initial states exactly). One source for
/// both (docs/MODEL.md): B = B_const + Σ α_m(q) S_m with trig-affine α_m, h from the Christoffel form.
#include <cmath>
#include <type_traits>
#include <vector>

#include <Eigen/Core>

#include "flexarm/model/arm_model.hpp"

namespace flexarm {

template <class T>
using VecT = Eigen::Matrix<T, Eigen::Dynamic, 1>;
template <class T>
using MatT = Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic>;

// For double, vectorised Eigen expressions; for a Jet, loops in which the model's constants stay
// double (a double times a Jet costs one multiply per derivative, a Jet times a Jet about two) and the
// structural zeros of S_m are skipped. Measured with bench_dynamics and bench_greybox (docs/MODEL.md).

/// v · q for a constant v.
template <class T, class Q>
T dot_const(const Vec& v, const Q& q) {
  if constexpr (std::is_arithmetic_v<T>) {
    return v.dot(q);
  } else {
    T r = T(0.0);
    for (Eigen::Index k = 0; k < v.size(); ++k)
      if (v(k) != 0.0) r += v(k) * q(k);  // the terms' vectors are mostly structural zeros
    return r;
  }
}

/// out += a · v for a constant vector v.
template <class T, class O>
void add_scaled_vector(O& out, const T& a, const Vec& v) {
  if constexpr (std::is_arithmetic_v<T>) {
    out.noalias() += a * v;
  } else {
    for (Eigen::Index k = 0; k < v.size(); ++k)
      if (v(k) != 0.0) out(k) += a * v(k);
  }
}

/// α_m(q) = c (a_c + b_c·q) + s (a_s + b_s·q), c = cos θ2, s = sin θ2, and (if g is given) its
/// gradient g = c b_c + s b_s + e_θ2 (−s (a_c + b_c·q) + c (a_s + b_s·q)).
template <class T, class Q, class G>
T inertia_term_value(const InertiaTerm& m, const T& c, const T& s, const Q& q, G* g) {
  const T lin_c = T(m.a_c) + dot_const<T>(m.b_c, q), lin_s = T(m.a_s) + dot_const<T>(m.b_s, q);
  if (g) {
    if constexpr (std::is_arithmetic_v<T>) {
      g->noalias() = c * m.b_c + s * m.b_s;
    } else {
      for (Eigen::Index k = 0; k < q.size(); ++k) {
        if (m.b_c(k) != 0.0 && m.b_s(k) != 0.0) {
          (*g)(k) = c * m.b_c(k) + s * m.b_s(k);
        } else if (m.b_s(k) != 0.0) {
          (*g)(k) = s * m.b_s(k);
        } else if (m.b_c(k) != 0.0) {
          (*g)(k) = c * m.b_c(k);
        } else {
          (*g)(k) = T(0.0);
        }
      }
    }
    (*g)(1) += -s * lin_c + c * lin_s;
  }
  return c * lin_c + s * lin_s;
}

/// out += a · M for a constant matrix M (for a Jet the structural zeros of S_m = x yᵀ + y xᵀ, rank
/// two and mostly zero, are skipped).
template <class T, class O>
void add_scaled(O& out, const T& a, const Mat& M) {
  if constexpr (std::is_arithmetic_v<T>) {
    out.noalias() += a * M;
  } else {
    for (Eigen::Index j = 0; j < M.cols(); ++j)
      for (Eigen::Index i = 0; i < M.rows(); ++i)
        if (M(i, j) != 0.0) out(i, j) += a * M(i, j);
  }
}

/// B(q) += weight · Σ α_m(q) S_m: the configuration-dependent part of the inertia.
template <class T, class Q, class W, class B>
void add_inertia_terms(const InertiaTerms& terms, const Q& q, const W& weight, B& out) {
  using std::cos;
  using std::sin;
  const T c = cos(T(q(1))), s = sin(T(q(1)));
  for (const auto& m : terms.terms) {
    const T alpha = weight * inertia_term_value<T>(m, c, s, q, static_cast<VecT<T>*>(nullptr));
    add_scaled(out, alpha, m.S);
  }
}

/// B(q) += weight · (B_const + Σ α_m(q) S_m) for one set of inertia terms.
template <class T, class Q, class W, class B>
void add_mass_matrix(const InertiaTerms& terms, const Q& q, const W& weight, B& out) {
  add_scaled(out, T(weight), terms.B_const);
  add_inertia_terms<T>(terms, q, weight, out);
}

/// Per-term values of add_bias_forces that the analytic state Jacobian reuses (double only).
struct InertiaTermRecord {
  std::vector<Vec>* grad{nullptr};
  std::vector<double>*alpha{nullptr}, *xq{nullptr}, *yq{nullptr}, *gq{nullptr};
};

/// h(q, qd) += weight · Σ_m [(∇α_m·qd) S_m qd − ½ (qdᵀ S_m qd) ∇α_m] (the Christoffel form), with
/// S_m = x yᵀ + y xᵀ: (∇α_m·qd)(y·qd) x + (∇α_m·qd)(x·qd) y − (x·qd)(y·qd) ∇α_m.
/// `g` is scratch of size nq; `record` (double only) keeps α_m, ∇α_m, x·qd, y·qd, ∇α_m·qd.
template <class T, class Q, class QD, class W, class H, class G>
void add_bias_forces(const InertiaTerms& terms, const Q& q, const QD& qd, const W& weight, H& h, G& g,
                     const InertiaTermRecord& record = {}) {
  using std::cos;
  using std::sin;
  const T c = cos(T(q(1))), s = sin(T(q(1)));
  for (size_t i = 0; i < terms.terms.size(); ++i) {
    const auto& m = terms.terms[i];
    const T alpha = inertia_term_value<T>(m, c, s, q, &g);
    const T xq = dot_const<T>(m.x, qd), yq = dot_const<T>(m.y, qd), gq = g.dot(qd);
    if constexpr (std::is_same_v<T, double>) {
      if (record.grad) {
        (*record.grad)[i] = g;
        (*record.alpha)[i] = alpha;
        (*record.xq)[i] = xq;
        (*record.yq)[i] = yq;
        (*record.gq)[i] = gq;
      }
    }
    const T a = weight * gq * yq, b = weight * gq * xq, d = weight * xq * yq;
    add_scaled_vector(h, a, m.x);
    add_scaled_vector(h, b, m.y);
    h.noalias() -= d * g;
  }
}

}  // namespace flexarm
