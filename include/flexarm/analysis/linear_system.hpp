#pragma once
/// @file A linear time-invariant system — x' = A x + B u (continuous) or x[k+1] = A x[k] + B u[k]
/// (sampled at T) with y = C x + D u — and what a control engineer reads off it: poles with natural
/// frequency and damping, transmission zeros, per-pole PBH controllability and observability, and the
/// frequency response. Pure linear algebra (Eigen); the arm's linearisation is model/arm_dynamics.hpp.
#include <complex>
#include <string>
#include <vector>

#include "flexarm/core/types.hpp"

namespace flexarm {

using Complex = std::complex<double>;
using CMat = Eigen::MatrixXcd;

struct StateSpace {
  Mat A, B, C, D;
  double T{0.0};  ///< 0: continuous; > 0: discrete, sampled at T [s]
  std::vector<std::string> states, inputs, outputs;  ///< names (may be empty)

  bool discrete() const { return T > 0; }
  int nx() const { return static_cast<int>(A.rows()); }
  int nu() const { return static_cast<int>(B.cols()); }
  int ny() const { return static_cast<int>(C.rows()); }
  /// The system from the inputs `in` to the outputs `out` (indices).
  StateSpace subsystem(const std::vector<int>& in, const std::vector<int>& out) const;
};

/// A pole (or zero) with its continuous-time equivalent s (λ itself, or ln(z)/T for a sampled system):
/// natural frequency |s|/2π and damping ratio −Re s/|s| (NaN at s = 0, a rigid-body mode).
struct Root {
  Complex value;  ///< λ or z
  Complex s;      ///< continuous equivalent
  double freq_hz{0.0};
  double damping{0.0};
};
/// The roots as Root records, sorted by frequency (then by imaginary part); real and imaginary parts
/// below 1e-9 of the largest |s| are rounding and set to 0 (an undamped mode has damping exactly 0).
std::vector<Root> roots_of(const std::vector<Complex>& values, double T);

/// The eigenvalues of A.
std::vector<Root> poles(const StateSpace& sys);

/// Transmission zeros: the finite generalised eigenvalues of the Rosenbrock pencil
/// ([A B; C D], [I 0; 0 0]) of a square system (ny = nu), by the QZ algorithm; the infinite ones
/// (|β| ≤ 1e-10 |α|, the relative degree's) are dropped. @throws InputError if ny != nu.
std::vector<Complex> transmission_zeros(const StateSpace& sys);

/// The PBH tests of one pole λ: controllability σ_min([λI − A, B]) / ‖[A B]‖₂ and observability
/// σ_min([λI − A; C]) / ‖[A; C]‖₂ of the balanced realisation — 0 (to rounding) when the mode cannot be
/// moved (seen) from the inputs (outputs),
/// small when it barely can. Relative to the system's own scale, so comparable across modes.
struct PbhTest {
  Complex pole;
  double controllability{0.0}, observability{0.0};
};
std::vector<PbhTest> pbh_tests(const StateSpace& sys);
/// Below this a PBH measure says "not controllable / not observable" (about 1e6 × machine epsilon).
inline constexpr double kPbhTolerance = 1e-10;

/// G(jω) = C (jωI − A)⁻¹ B + D, or G(e^{jωT}) for a sampled system, at ω [rad/s] (ny × nu).
CMat frequency_response(const StateSpace& sys, double omega);

/// n frequencies [rad/s] log-spaced from `lo` to `hi`.
std::vector<double> log_frequencies(double lo, double hi, int n);

/// A frequency range that shows every pole and zero: a decade below the lowest non-zero one to a decade
/// above the highest (for a sampled system, up to the Nyquist frequency π/T).
std::pair<double, double> frequency_range(const StateSpace& sys, const std::vector<Complex>& zeros = {});

}  // namespace flexarm
