#pragma once
/// @file The immutable assumed-mode model of the planar two-link flexible arm (De Luca & Siciliano 1991).
///
/// Generalised coordinates q = [theta1, theta2, delta_1,1..delta_1,n1, delta_2,1..delta_2,n2] (dim nq).
/// theta2 is measured from the tangent at the tip of link 1. Dynamics (horizontal plane, no gravity):
///   B(q) qdd + h(q, qd) + K q + D qd = [tau1, tau2, 0, ..., 0]^T.
/// The inertia matrix keeps the terms up to first order in the deflections (docs/MODEL.md derives it;
/// ArmParams::inertia_expansion chooses the consistent expansion or De Luca–Siciliano's closed form);
/// it has the structure
///   B(q) = B_c + sum_m alpha_m(q) (x_m y_m^T + y_m x_m^T),
///   alpha_m(q) = cos(theta2) (a_cm + b_cm . q) + sin(theta2) (a_sm + b_sm . q),
/// with constant B_c, x_m, y_m, b_cm, b_sm that depend on the tip payload. h follows exactly from the
/// Christoffel symbols of this B, and so does the state Jacobian.
#include <vector>

#include "flexarm/core/types.hpp"
#include "flexarm/model/arm_params.hpp"
#include "flexarm/model/beam_modes.hpp"

namespace flexarm {

/// One configuration-dependent term alpha(q) * (x y^T + y x^T) of the inertia matrix.
struct InertiaTerm {
  double a_c{0.0}, a_s{0.0};  ///< constant parts multiplying cos(theta2), sin(theta2)
  Vec b_c, b_s;               ///< linear parts (zero on the joint entries)
  Vec x, y;                   ///< the rank-2 direction pair
  Mat S;                      ///< x y^T + y x^T, precomputed
};

/// The inertia data for one tip payload. Built by ArmModel::inertia_terms(); cheap to rebuild at a
/// payload step. The mode shapes are those of the nominal payload: a step changes only mass terms.
struct InertiaTerms {
  PayloadParams payload;
  Mat B_const;                     ///< nq x nq
  std::vector<InertiaTerm> terms;  ///< four terms for the two-link arm (five for de_luca_siciliano)
};

/// Immutable model: modes, stiffness, damping and the nominal inertia data.
class ArmModel {
 public:
  /// @throws InputError when a parameter is not physical (see validate()).
  explicit ArmModel(const ArmParams& params);

  const ArmParams& params() const { return params_; }
  int nq() const { return nq_; }
  int nx() const { return 2 * nq_; }
  int n_modes(int link) const { return modes_[static_cast<size_t>(link)].count(); }
  /// Index in q of delta_{link, j} (link 0 or 1, mode j from 0).
  int delta_index(int link, int j) const { return 2 + (link == 0 ? 0 : n_modes(0)) + j; }
  const BeamModes& modes(int link) const { return modes_[static_cast<size_t>(link)]; }
  const Mat& stiffness() const { return K_; }
  const Mat& damping() const { return D_; }
  const InertiaTerms& nominal_inertia() const { return nominal_; }

  /// Inertia data for a tip payload (mass, inertia about the tip) other than the nominal one.
  InertiaTerms inertia_terms(const PayloadParams& payload) const;

  /// Transverse tip deflection of each link in its own frame, w_ie = sum_j phi_ij(l_i) delta_ij [m].
  Vec2 tip_deflections(const Eigen::Ref<const Vec>& q) const;
  /// Cartesian tip position; the link-2 base frame is R(theta1) E1 R(theta2), E1 the rotation by
  /// link 1's tip slope w1e' (consistent expansion), or De Luca–Siciliano's linearised
  /// E1 = [1 -w1e'; w1e' 1] (plant.inertia_expansion: de_luca_siciliano): the kinematics each
  /// expansion's kinetic energy is built on.
  Vec2 tip_position(const Eigen::Ref<const Vec>& q) const;

 private:
  ArmParams params_;
  int nq_{0};
  std::array<BeamModes, 2> modes_;
  Mat K_, D_;
  InertiaTerms nominal_;
};

/// Checks every physical parameter; the message names the parameter and the value.
/// @throws InputError on the first bad value.
void validate(const ArmParams& params);

}  // namespace flexarm
