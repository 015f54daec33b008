#pragma once
/// @file The arm (ArmParams) as a parametric model for grey-box identification: a chosen subset
/// of its physical parameters free, everything else from the plant. The parameters that can be
/// estimated are those that leave the assumed-mode basis unchanged, so that the model's derivatives
/// are exact (the right-hand side is templated on the scalar type, for Ceres Jets):
///   plant.links[i].EI        K of link i's modes scales with EI (the clamped–mass mode shapes and
///                            βl depend on the mass ratios only, not on EI), D with √EI;
///   plant.damping.modal_zeta D of every mode, 2 ζ m ω;
///   plant.damping.joint_viscous[i];
///   plant.payload.mass, plant.payload.inertia
///                            the tip body, with the mode shapes held at the plant's payload (as
///                            for a payload step in the simulator); B(q) is affine in them, evaluated
///                            exactly as B(0) + m (B(1) − B(0)).
/// The input is the two joint torques held constant over each sample (zero-order hold); the state is
/// integrated by classical RK4 with a fixed number of substeps per sample.
#include <string>
#include <vector>

#include "flexarm/model/arm_params.hpp"
#include "flexarm/model/arm_dynamics.hpp"
#include "flexarm/model/arm_dynamics_t.hpp"

namespace flexarm {

struct GreyParameter {
  enum class Kind { kEI, kModalZeta, kJointViscous, kPayloadMass, kPayloadInertia };
  std::string key;
  Kind kind{Kind::kEI};
  int index{0};           ///< link or joint
  double nominal{0.0};    ///< the plant's value (the default start)
  double scale{1.0};      ///< typical size (the solver works on value / scale)
  double lower{0.0}, upper{0.0};
};

class GreyBoxModel {
 public:
  /// @throws InputError for a key that is not estimable (the message lists the ones that are) or a
  /// key given twice.
  GreyBoxModel(const ArmParams& plant, const std::vector<std::string>& keys);
  /// The same with the bounds and scales of `box` (the same keys, in order): a model rebuilt at an
  /// estimate (the mode-basis refits) keeps the box of the user's plant, not one around the estimate.
  GreyBoxModel(const ArmParams& plant, const std::vector<std::string>& keys, const std::vector<GreyParameter>& box);

  int nq() const { return model_.nq(); }
  int nx() const { return 2 * model_.nq(); }
  int np() const { return static_cast<int>(params_.size()); }
  const std::vector<GreyParameter>& parameters() const { return params_; }
  const ArmModel& nominal_model() const { return model_; }
  const ArmParams& plant() const { return plant_; }
  Vec nominal_values() const;

  /// Outputs that can be measured: theta1, theta2, dtheta1, dtheta2, tip_defl1, tip_defl2.
  static const std::vector<std::string>& output_names();
  /// y = C x for the named outputs (all linear in the state). @throws InputError for an unknown name.
  Mat output_matrix(const std::vector<std::string>& outputs) const;

  /// xdot = f(x, tau; p) with p the parameter values (not scaled); x and xdot any Eigen vectors of
  /// scalar T (xdot is resized). Allocates nothing for T a fixed-size Jet (the fit's hot loop).
  /// @return false if B is not positive definite.
  template <class T, class X, class XD>
  bool derivative(const T* p, const X& x, const Vec2& tau, XD& xdot) const;
  /// One sample of length dt with the torque held: RK4 in `substeps` steps.
  template <class T, class X>
  bool step(const T* p, X& x, const Vec2& tau, double dt, int substeps) const;

  /// The model at fixed parameter values, in double, for the fit's analytic derivatives: the inertia
  /// terms of the tip body at the values (B and h are affine in it, so this one set is the weighted sum
  /// derivative() evaluates), the diagonals of K and D, and their derivatives with respect to each value.
  struct Point {
    InertiaTerms terms;
    Vec k, d;    ///< diagonals of K and D
    Mat dk, dd;  ///< nq x np: d k / d p_i, d d / d p_i
  };
  Point point(const double* p) const;
  /// Mutable buffers of jacobians() (one per thread): nothing is allocated per call.
  struct Workspace {
    explicit Workspace(const GreyBoxModel& m);
    ArmWorkspace arm;
    Vec dr, h0, h1, qdd;
    Mat B0, B1;
  };
  /// xdot = f(x, tau) at a point with, when asked, A = ∂f/∂x (nx x nx) and F = ∂f/∂p (nx x np), exact:
  /// the simulator's analytic state Jacobian, and ∂f/∂p = [0; B⁻¹(−∂K/∂p q − ∂D/∂p qd − ∂B/∂p qdd − ∂h/∂p)]
  /// with ∂B/∂m, ∂h/∂m the differences of the unit tip-body term sets. Equal to derivative() and its Jets
  /// to rounding (greybox_test). @return false if B is not positive definite.
  bool jacobians(const Point& pt, const Vec& x, const Vec2& tau, Workspace& ws, Vec& xdot, Mat* A, Mat* F) const;

  /// Largest |eigenvalue| [rad/s] of the model linearised at rest at the nominal values (the
  /// substep choice: RK4 with h·ω_max ≤ 0.5).
  double max_rate() const;

  /// The plant with these values set (the keys' fields of ArmParams; values within the box).
  ArmParams plant_with(const Vec& values) const;

 private:
  /// The model's physical values at the parameters p (the plant's where not estimated).
  template <class T>
  struct Values {
    T ei_ratio[2];  ///< EI over the plant's, per link
    T zeta;
    T visc[2];
    T mp, Jp;       ///< tip body
  };
  template <class T>
  Values<T> values_of(const T* p) const;

  ArmParams plant_;
  ArmModel model_;
  std::vector<GreyParameter> params_;
  InertiaTerms base_, mass_one_, inertia_one_;  ///< tip body (0, J0), (1, J0), (0, J0 + 1) with the nominal mode shapes
  bool mass_free_{false}, inertia_free_{false};  ///< payload mass / inertia estimated (else one term set: the plant's)
  Vec k0_, m_omega0_;        ///< K's diagonal at the nominal EI; modal mass × ω per deflection coordinate
  std::vector<int> link_of_; ///< link of each q coordinate (−1 for the joints)
};

// ---- implementation of the templates ----

/// Capacity of the templated right-hand side's vectors and matrices: nq = 2 + at most 4 modes per link.
/// Fixed-capacity storage keeps the Jet evaluation off the heap (measured: bench_greybox).
inline constexpr int kMaxCoordinates = 10;
template <class T>
using CoordVecT = Eigen::Matrix<T, Eigen::Dynamic, 1, 0, kMaxCoordinates, 1>;
template <class T>
using CoordMatT = Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxCoordinates, kMaxCoordinates>;
template <class T>
using StateVecT = Eigen::Matrix<T, Eigen::Dynamic, 1, 0, 2 * kMaxCoordinates, 1>;

template <class T>
GreyBoxModel::Values<T> GreyBoxModel::values_of(const T* p) const {
  const auto& pr = plant_;
  Values<T> v{{T(1.0), T(1.0)},
              T(pr.damping.modal_zeta),
              {T(pr.damping.joint_viscous[0]), T(pr.damping.joint_viscous[1])},
              T(pr.payload.mass),
              T(pr.payload.inertia)};
  for (size_t i = 0; i < params_.size(); ++i) {
    const auto& g = params_[i];
    switch (g.kind) {
      case GreyParameter::Kind::kEI: v.ei_ratio[g.index] = p[i] / g.nominal; break;
      case GreyParameter::Kind::kModalZeta: v.zeta = p[i]; break;
      case GreyParameter::Kind::kJointViscous: v.visc[g.index] = p[i]; break;
      case GreyParameter::Kind::kPayloadMass: v.mp = p[i]; break;
      case GreyParameter::Kind::kPayloadInertia: v.Jp = p[i]; break;
    }
  }
  return v;
}

template <class T, class X, class XD>
bool GreyBoxModel::derivative(const T* p, const X& x, const Vec2& tau, XD& xdot) const {
  using std::sqrt;
  const int n = nq();
  const CoordVecT<T> q = x.head(n), qd = x.tail(n);
  const auto& pr = plant_;
  const Values<T> v = values_of(p);
  const T(&ei_ratio)[2] = v.ei_ratio;
  const T(&visc)[2] = v.visc;
  const T &zeta = v.zeta, &mp = v.mp, &Jp = v.Jp;
  CoordMatT<T> B = CoordMatT<T>::Zero(n, n);
  CoordVecT<T> h = CoordVecT<T>::Zero(n), g(n);
  if (!mass_free_ && !inertia_free_) {
    // The payload is the plant's: its own term set (B is affine in the tip body, so this is the
    // weighted sum below with constant weights, evaluated once).
    add_mass_matrix<T>(model_.nominal_inertia(), q, 1.0, B);
    add_bias_forces<T>(model_.nominal_inertia(), q, qd, 1.0, h, g);
  } else {
    // B and h are affine in the tip body's (mass, inertia): weights of the three term sets (a set of
    // weight identically zero is skipped: the inertia set when the inertia is the plant's).
    const T w_mass = mp, w_inertia = Jp - T(pr.payload.inertia), w_base = T(1.0) - w_mass - w_inertia;
    add_mass_matrix<T>(base_, q, w_base, B);
    add_bias_forces<T>(base_, q, qd, w_base, h, g);
    add_mass_matrix<T>(mass_one_, q, w_mass, B);
    add_bias_forces<T>(mass_one_, q, qd, w_mass, h, g);
    if (inertia_free_) {
      add_mass_matrix<T>(inertia_one_, q, w_inertia, B);
      add_bias_forces<T>(inertia_one_, q, qd, w_inertia, h, g);
    }
  }
  CoordVecT<T> rhs = -h;
  rhs(0) += tau(0) - visc[0] * qd(0);
  rhs(1) += tau(1) - visc[1] * qd(1);
  for (int k = 2; k < n; ++k) {
    const int link = link_of_[static_cast<size_t>(k)];
    const T r = ei_ratio[link];
    rhs(k) -= k0_(k) * r * q(k) + T(2.0) * zeta * m_omega0_(k) * sqrt(r) * qd(k);
  }
  // Cholesky solve B qdd = rhs (n ≤ 10: written out, so that any scalar type works), in place in B's
  // lower triangle.
  for (int j = 0; j < n; ++j) {
    T d = B(j, j);
    for (int k = 0; k < j; ++k) d -= B(j, k) * B(j, k);
    if (!(d > T(0.0))) return false;
    B(j, j) = sqrt(d);
    for (int i = j + 1; i < n; ++i) {
      T s = B(i, j);
      for (int k = 0; k < j; ++k) s -= B(i, k) * B(j, k);
      B(i, j) = s / B(j, j);
    }
  }
  for (int i = 0; i < n; ++i) {
    for (int k = 0; k < i; ++k) rhs(i) -= B(i, k) * rhs(k);
    rhs(i) /= B(i, i);
  }
  xdot.resize(2 * n);
  for (int i = n - 1; i >= 0; --i) {
    T s = rhs(i);
    for (int k = i + 1; k < n; ++k) s -= B(k, i) * xdot(n + k);
    xdot(n + i) = s / B(i, i);
  }
  xdot.head(n) = qd;
  return true;
}

template <class T, class X>
bool GreyBoxModel::step(const T* p, X& x, const Vec2& tau, double dt, int substeps) const {
  const double h = dt / substeps;
  StateVecT<T> k1, k2, k3, k4, xt;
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
