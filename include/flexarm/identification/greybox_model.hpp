#pragma once
/// @file The arm of a problem file as a parametric model for grey-box identification: a chosen subset
/// of its physical parameters free, everything else from the problem. The parameters that can be
/// estimated are those that leave the assumed-mode basis unchanged, so that the model's derivatives
/// are exact (the right-hand side is templated on the scalar type, for Ceres Jets):
///   plant.links[i].EI        K of link i's modes scales with EI (the clamped–mass mode shapes and
///                            βl depend on the mass ratios only, not on EI), D with √EI;
///   plant.damping.modal_zeta D of every mode, 2 ζ m ω;
///   plant.damping.joint_viscous[i];
///   plant.payload.mass, plant.payload.inertia
///                            the tip body, with the mode shapes held at the problem's payload (as
///                            for a payload step in the simulator); B(q) is affine in them, evaluated
///                            exactly as B(0) + m (B(1) − B(0)).
/// The input is the two joint torques held constant over each sample (zero-order hold); the state is
/// integrated by classical RK4 with a fixed number of substeps per sample.
#include <string>
#include <vector>

#include "flexarm/io/problem.hpp"
#include "flexarm/model/arm_dynamics_t.hpp"

namespace flexarm {

struct GreyParameter {
  enum class Kind { kEI, kModalZeta, kJointViscous, kPayloadMass, kPayloadInertia };
  std::string key;
  Kind kind{Kind::kEI};
  int index{0};           ///< link or joint
  double nominal{0.0};    ///< the problem's value (the default start)
  double scale{1.0};      ///< typical size (the solver works on value / scale)
  double lower{0.0}, upper{0.0};
};

class GreyBoxModel {
 public:
  /// @throws InputError for a key that is not estimable (the message lists the ones that are) or a
  /// key given twice.
  GreyBoxModel(const Problem& problem, const std::vector<std::string>& keys);
  /// The same with the bounds and scales of `box` (the same keys, in order): a model rebuilt at an
  /// estimate (the mode-basis refits) keeps the box of the user's problem, not one around the estimate.
  GreyBoxModel(const Problem& problem, const std::vector<std::string>& keys, const std::vector<GreyParameter>& box);

  int nq() const { return model_.nq(); }
  int nx() const { return 2 * model_.nq(); }
  int np() const { return static_cast<int>(params_.size()); }
  const std::vector<GreyParameter>& parameters() const { return params_; }
  const ArmModel& nominal_model() const { return model_; }
  const Problem& problem() const { return problem_; }
  Vec nominal_values() const;

  /// Outputs that can be measured: theta1, theta2, dtheta1, dtheta2, tip_defl1, tip_defl2.
  static const std::vector<std::string>& output_names();
  /// y = C x for the named outputs (all linear in the state). @throws InputError for an unknown name.
  Mat output_matrix(const std::vector<std::string>& outputs) const;

  /// xdot = f(x, tau; p) with p the parameter values (not scaled). @return false if B is not positive
  /// definite.
  template <class T>
  bool derivative(const T* p, const VecT<T>& x, const Vec2& tau, VecT<T>& xdot) const;
  /// One sample of length dt with the torque held: RK4 in `substeps` steps.
  template <class T>
  bool step(const T* p, VecT<T>& x, const Vec2& tau, double dt, int substeps) const;

  /// Largest |eigenvalue| [rad/s] of the model linearised at rest at the nominal values (the
  /// substep choice: RK4 with h·ω_max ≤ 0.5).
  double max_rate() const;

  /// The problem with these values set (validated).
  Problem problem_with(const Vec& values) const;

 private:
  Problem problem_;
  ArmModel model_;
  std::vector<GreyParameter> params_;
  InertiaTerms base_, mass_one_, inertia_one_;  ///< tip body (0, J0), (1, J0), (0, J0 + 1) with the nominal mode shapes
  Vec k0_, m_omega0_;        ///< K's diagonal at the nominal EI; modal mass × ω per deflection coordinate
  std::vector<int> link_of_; ///< link of each q coordinate (−1 for the joints)
};

// ---- implementation of the templates ----

template <class T>
bool GreyBoxModel::derivative(const T* p, const VecT<T>& x, const Vec2& tau, VecT<T>& xdot) const {
  using std::sqrt;
  const int n = nq();
  const VecT<T> q = x.head(n), qd = x.tail(n);
  const auto& pr = problem_.plant;
  // Parameter values (the problem's unless estimated).
  T ei_ratio[2] = {T(1.0), T(1.0)};
  T zeta = T(pr.damping.modal_zeta);
  T visc[2] = {T(pr.damping.joint_viscous[0]), T(pr.damping.joint_viscous[1])};
  T mp = T(pr.payload.mass), Jp = T(pr.payload.inertia);
  for (size_t i = 0; i < params_.size(); ++i) {
    const auto& g = params_[i];
    switch (g.kind) {
      case GreyParameter::Kind::kEI: ei_ratio[g.index] = p[i] / g.nominal; break;
      case GreyParameter::Kind::kModalZeta: zeta = p[i]; break;
      case GreyParameter::Kind::kJointViscous: visc[g.index] = p[i]; break;
      case GreyParameter::Kind::kPayloadMass: mp = p[i]; break;
      case GreyParameter::Kind::kPayloadInertia: Jp = p[i]; break;
    }
  }
  MatT<T> B = MatT<T>::Zero(n, n);
  VecT<T> h = VecT<T>::Zero(n);
  // B and h are affine in the tip body's (mass, inertia): weights of the three term sets.
  const T w_mass = mp, w_inertia = Jp - T(pr.payload.inertia), w_base = T(1.0) - w_mass - w_inertia;
  add_mass_matrix<T>(base_, q, w_base, B);
  add_mass_matrix<T>(mass_one_, q, w_mass, B);
  add_mass_matrix<T>(inertia_one_, q, w_inertia, B);
  VecT<T> g(n);
  add_bias_forces<T>(base_, q, qd, w_base, h, g);
  add_bias_forces<T>(mass_one_, q, qd, w_mass, h, g);
  add_bias_forces<T>(inertia_one_, q, qd, w_inertia, h, g);
  VecT<T> rhs = -h;
  rhs(0) += tau(0) - visc[0] * qd(0);
  rhs(1) += tau(1) - visc[1] * qd(1);
  for (int k = 2; k < n; ++k) {
    const int link = link_of_[static_cast<size_t>(k)];
    const T r = ei_ratio[link];
    rhs(k) -= k0_(k) * r * q(k) + T(2.0) * zeta * m_omega0_(k) * sqrt(r) * qd(k);
  }
  // Cholesky solve B qdd = rhs (n ≤ 10: written out, so that any scalar type works).
  MatT<T> L = MatT<T>::Zero(n, n);
  for (int j = 0; j < n; ++j) {
    T d = B(j, j);
    for (int k = 0; k < j; ++k) d -= L(j, k) * L(j, k);
    if (!(d > T(0.0))) return false;
    L(j, j) = sqrt(d);
    for (int i = j + 1; i < n; ++i) {
      T s = B(i, j);
      for (int k = 0; k < j; ++k) s -= L(i, k) * L(j, k);
      L(i, j) = s / L(j, j);
    }
  }
  VecT<T> z(n);
  for (int i = 0; i < n; ++i) {
    T s = rhs(i);
    for (int k = 0; k < i; ++k) s -= L(i, k) * z(k);
    z(i) = s / L(i, i);
  }
  xdot.resize(2 * n);
  for (int i = n - 1; i >= 0; --i) {
    T s = z(i);
    for (int k = i + 1; k < n; ++k) s -= L(k, i) * xdot(n + k);
    xdot(n + i) = s / L(i, i);
  }
  xdot.head(n) = qd;
  return true;
}

template <class T>
bool GreyBoxModel::step(const T* p, VecT<T>& x, const Vec2& tau, double dt, int substeps) const {
  const double h = dt / substeps;
  VecT<T> k1, k2, k3, k4, xt;
  for (int s = 0; s < substeps; ++s) {
    if (!derivative(p, x, tau, k1)) return false;
    xt = x + (0.5 * h) * k1;
    if (!derivative(p, xt, tau, k2)) return false;
    xt = x + (0.5 * h) * k2;
    if (!derivative(p, xt, tau, k3)) return false;
    xt = x + h * k3;
    if (!derivative(p, xt, tau, k4)) return false;
    x += (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
  }
  return true;
}

}  // namespace flexarm
