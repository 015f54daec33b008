#pragma once
/// @file A sampled plant P (u → y, y = C x, no feedthrough) in feedback with a compensator K (y → u,
/// u = K y: the sign is the compensator's, a state feedback u = −K x is K = −K): the closed loop, the
/// loop broken at each plant input and at each plant output with the others closed (loop-at-a-time
/// margins, analysis/loop_margins.hpp), the MIMO balanced disk margins at the inputs and at the
/// outputs, and the peaks of the sensitivities.
///
/// With L_in = −K P and L_out = −P K (the loop closes as 1/(I + L)), S = (I + L)⁻¹, T = I − S:
///  * the MIMO balanced disk margin α = 1 / max_ω μ(S − I/2) over diagonal complex perturbations — every
///    channel may change by an independent gain f ∈ [(2 − α)/(2 + α), (2 + α)/(2 − α)] and phase
///    ±2 atan(α/2) at once (Seiler, Packard & Gahinet 2020, skew 0). μ is bounded above by
///    min_D σ̄(D M D⁻¹) over positive diagonal D (coordinate search in log d, convex): for two channels
///    the bound is μ itself (Doyle 1982), for more it is conservative — the α reported is then a
///    lower bound of the margin;
///  * ‖S‖∞ and ‖T‖∞ (largest singular value over frequency) at the inputs and at the outputs.
/// A static compensator (no state) is a state feedback when the plant's output is its state.
#include <string>
#include <vector>

#include "flexarm/analysis/linear_system.hpp"
#include "flexarm/analysis/loop_margins.hpp"

namespace flexarm {

struct MimoMargin {
  double alpha{0.0};                  ///< 0 when the closed loop is unstable
  double omega{0.0};                  ///< where μ(S − I/2) peaks [rad/s]
  double gain_low{1.0}, gain_high{1.0}, phase_deg{0.0};
  double peak_S{NAN}, omega_S{NAN};   ///< ‖S‖∞ and where
  double peak_T{NAN}, omega_T{NAN};   ///< ‖T‖∞ and where
};

struct FeedbackAnalysis {
  Mat closed;                 ///< the closed loop's transition matrix, [x; ξ]
  double spectral_radius{NAN};
  std::vector<StateSpace> input_loops, output_loops;  ///< L at each input / output, the others closed
  std::vector<LoopMargins> input_margins, output_margins;
  MimoMargin inputs, outputs;
  bool stable() const { return spectral_radius < 1.0; }
};

/// @param plant discrete, D = 0; @param compensator discrete at the same T, inputs = plant outputs,
///   outputs = plant inputs; @param output_loops whether to break the loop at each plant output too
///   (not for a state feedback, whose "outputs" are the states).
/// @throws InputError for sizes or sample times that do not fit.
FeedbackAnalysis analyse_feedback(const StateSpace& plant, const StateSpace& compensator, bool output_loops,
                                  int points = 2000);

/// The closed loop's transition matrix [[A + B Dk C, B Ck], [Bk C, Ak]].
Mat closed_loop_matrix(const StateSpace& plant, const StateSpace& compensator);

/// σ̄ bound of μ over diagonal complex perturbations: min over positive diagonal D of σ̄(D M D⁻¹), by
/// golden sections on each log d_i in turn until it stalls. `start` (log d, updated) warm-starts a sweep
/// over frequency.
double mu_upper_bound(const CMat& M, Eigen::VectorXd* start = nullptr);

/// The input and output sensitivity at ω: S_in = (I − K P)⁻¹ (nu × nu), S_out = (I − P K)⁻¹ (ny × ny).
CMat input_sensitivity(const StateSpace& plant, const StateSpace& compensator, double omega);
CMat output_sensitivity(const StateSpace& plant, const StateSpace& compensator, double omega);

}  // namespace flexarm
