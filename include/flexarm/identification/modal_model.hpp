#pragma once
/// @file Discrete-time modal model, stable by construction: N modes, each a complex pole pair
/// z = r e^{+-i theta} with r = r_max / (1 + e^-rho), r_max = 1 - 1e-9 (so that r < 1 also after rounding,
/// whatever rho: a damping floor of ~1e-9 / theta), and theta = pi / (1 + e^-phi) in (0, pi), in
/// the real block A_k = r [cos theta, -sin theta; sin theta, cos theta]. Input and output of mode k:
/// B_k (2 x m) with its first column fixed to [1; 0] (the 2 x 2 matrices that commute with A_k would
/// otherwise make the residues non-unique), C_k (p x 2) free; feed-through D (p x m); initial state x0.
/// Parameter vector: per mode [rho, phi, B_k(:, 1..m-1) column-major, C_k column-major], then vec(D),
/// then x0 (2N). A per-sample frequency f = theta / (2 pi) cycles/sample (or Hz with a sample time),
/// damping zeta = -ln r / sqrt(ln^2 r + theta^2) (the continuous-time pole's).
#include <cmath>
#include <string>
#include <vector>

#include "flexarm/identification/subspace.hpp"

namespace flexarm {

inline constexpr double kModalRadiusMax = 1.0 - 1e-9;

/// 1 / (1 + e^-x) without overflow for either sign; a template so that Ceres Jets go through it too.
template <typename T>
T modal_logistic(const T& x) {
  using std::exp;
  if (x >= T(0.0)) return T(1.0) / (T(1.0) + exp(-x));
  const T e = exp(x);
  return e / (T(1.0) + e);
}
/// The pole radius r of parameter rho and the pole angle theta of parameter phi.
template <typename T>
T modal_radius(const T& rho) {
  return T(kModalRadiusMax) * modal_logistic(rho);
}
template <typename T>
T modal_angle(const T& phi) {
  return T(M_PI) * modal_logistic(phi);
}

struct ModalLayout {
  int modes{0}, inputs{0}, outputs{0};
  int per_mode() const { return 2 + 2 * (inputs - 1) + 2 * outputs; }
  int size() const { return modes * per_mode() + outputs * inputs + 2 * modes; }
  int d_offset() const { return modes * per_mode(); }
  int x0_offset() const { return d_offset() + outputs * inputs; }
};

/// Parameters -> state-space model (2N states).
StateSpaceModel modal_to_state_space(const ModalLayout& layout, const Vec& theta);

/// A state-space model whose A has complex pole pairs -> modal parameters (eigen-decomposition, block
/// form, residue normalisation). Real or unstable poles are replaced (a real pair by a pole pair of the
/// same modulus at a small angle, r >= 1 by 0.999) and `notes` says so.
Vec state_space_to_modal(const ModalLayout& layout, const StateSpaceModel& model, std::vector<std::string>& notes);

/// The name of parameter i: mode1.rho, mode1.phi, mode1.B[r][j], mode1.C[i][c], D[i][j], x0[i].
std::string modal_parameter_name(const ModalLayout& layout, int index);

/// Natural frequency (cycles per sample) and damping ratio of mode k.
double modal_frequency(const Vec& theta, const ModalLayout& layout, int k);
double modal_damping(const Vec& theta, const ModalLayout& layout, int k);

}  // namespace flexarm
