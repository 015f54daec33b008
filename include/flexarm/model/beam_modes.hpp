#pragma once
/// @file Assumed modes of a clamped Euler–Bernoulli beam carrying a tip body (clamped–mass modes).
///
/// Beam: EI w'''' + rho w_tt = 0 on [0, l], clamped at x = 0; at x = l a rigid tip body of mass M and
/// rotational inertia J gives (from the variation of the Lagrangian)
///   EI w''(l) = J w_tt'(l) ... i.e.  EI phi''(l) - J w^2 phi'(l) = 0,   EI phi'''(l) + M w^2 phi(l) = 0.
/// In the variable z = beta x (beta^4 = rho w^2 / EI) a mode is written in the numerically stable basis
///   phi(z) = A sin z + B cos z + C e^{-z} + D e^{z - beta l},
/// whose four coefficients are O(1) for every root, so the frequency determinant and the mode shapes
/// do not suffer the cancellation of the textbook sinh/cosh form.  Normalisation (De Luca–Siciliano):
///   int rho phi_j phi_k + M phi_j(l) phi_k(l) + J phi_j'(l) phi_k'(l) = m delta_jk,  m = rho l,
/// with the sign fixed by phi''(0) > 0.
#include <vector>

#include "flexarm/core/types.hpp"

namespace flexarm {

/// Data of one beam for the modal analysis (SI units).
struct BeamSpec {
  double length{0.0};           ///< l [m]
  double mass_per_length{0.0};  ///< rho [kg/m]
  double EI{0.0};               ///< flexural rigidity [N m^2]
  double tip_mass{0.0};         ///< M, tip body mass [kg]
  double tip_inertia{0.0};      ///< J, tip body rotational inertia about the tip [kg m^2]
  int modes{2};                 ///< number of modes (1..4 supported by the model; any >= 1 here)
};

/// The modes of one beam and the modal integrals the dynamic model needs.
struct BeamModes {
  BeamSpec spec;
  double modal_mass{0.0};          ///< m = rho l [kg]; the normalisation constant
  std::vector<double> beta_l;      ///< dimensionless roots beta_j l of the frequency equation
  std::vector<double> omega;       ///< natural frequencies [rad/s]
  std::vector<double> freq_hz;     ///< natural frequencies [Hz]
  Vec phi_tip;                     ///< phi_j(l)
  Vec dphi_tip;                    ///< phi_j'(l) [1/m]
  Vec ddphi_root;                  ///< phi_j''(0) [1/m^2] (> 0 by the sign convention)
  Vec int_rho_phi;                 ///< int_0^l rho phi_j dx [kg]
  Vec int_rho_x_phi;               ///< int_0^l rho x phi_j dx [kg m]
  Mat int_rho_phi_phi;             ///< int_0^l rho phi_j phi_k dx [kg] (beam only, without the tip body)
  Mat coeffs;                      ///< 4 x modes: (A, B, C, D) of each mode in the stable basis

  int count() const { return static_cast<int>(beta_l.size()); }
  /// d^order phi_j / dx^order at x in [0, l], order 0..3.
  double shape(int j, double x, int order = 0) const;
};

/// Scaled frequency determinant at beta l = x for tip ratios mu = M/(rho l), jr = J/(rho l^3).
/// Exposed for tests; its roots are the beta_j l.
double clamped_mass_frequency_determinant(double x, double mu, double jr);

/// Computes the first `spec.modes` clamped–mass modes. Roots are bracketed by a scan of the
/// determinant and refined by bisection to machine precision.
/// @throws InputError if the spec is not physical (non-positive length, rho, EI; negative tip data).
BeamModes compute_clamped_mass_modes(const BeamSpec& spec);

}  // namespace flexarm
