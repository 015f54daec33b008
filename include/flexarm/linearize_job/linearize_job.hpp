#pragma once
/// @file The linearize job (`flexarm linearize PROBLEM`): the problem's arm linearised at rest at a
/// configuration (continuous, and ZOH-sampled at the control period) with the outputs asked for, its
/// poles, PBH tests, transmission zeros (square system, and per input–output pair), frequency
/// responses over a range that shows every pole and zero; with a controller, the sampled closed loop
/// (the controller's torque map linearised, or its exact compensator — the LQG loop's Kalman filter —
/// simulation/sampled_loop.hpp) and the loop broken at each plant input and (through sensors) each
/// reading with its gain, phase and disk margins, the MIMO disk margins and the sensitivity peaks
/// (analysis/feedback_loop.hpp).
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "flexarm/analysis/linear_system.hpp"
#include "flexarm/analysis/feedback_loop.hpp"
#include "flexarm/analysis/loop_margins.hpp"
#include "flexarm/core/table.hpp"
#include "flexarm/model/arm_params.hpp"
#include "flexarm/schema/problem.hpp"
#include "flexarm/simulation/sampled_loop.hpp"

namespace flexarm {

struct LinearizeOptions {
  /// The configuration (nq values: joint angles, then zero deflections; or the 2 joint angles alone),
  /// within the joint limits; empty: q = 0, or with a controller the reference's start.
  std::vector<double> q;
  /// y = C x: theta1, theta2, dtheta1, dtheta2, tip_defl1, tip_defl2, strain1, strain2.
  std::vector<std::string> outputs{"theta1", "theta2", "tip_defl1", "tip_defl2"};
  /// Frequency responses "INPUT:OUTPUT"; empty: every input with every output.
  std::vector<std::string> bode;
  int points{400};         ///< frequencies, log-spaced, in [10, 100000]
  std::string controller;  ///< a controller the problem defines; empty: the open-loop arm
};

/// The output names linearize knows, in order.
const std::vector<std::string>& linearize_output_names();

enum class LinearizeStatus { kOk, kClosedLoopUnstable };
std::string to_string(LinearizeStatus s);

/// The loop broken at one plant input, the other closed: L_i = −Kc_i (zI − Ad − Bd_o Kc_o)⁻¹ Bd_i.
struct BrokenLoop {
  std::string break_at;           ///< the input's name
  LoopMargins margins;
  std::vector<Complex> response;  ///< L_i(e^{jωT}) on `omega` (NaN above the Nyquist frequency)
};

struct LinearizeReport {
  LinearizeStatus status{LinearizeStatus::kOk};
  std::string message;  ///< why, when not ok
  Vec q;
  PayloadParams payload;   ///< carried at t = 0
  double T{0.0};           ///< the control period (the sampling of `sampled`)
  StateSpace continuous;   ///< x' = A x + B u, y = C x + D u; names of states, inputs, outputs
  StateSpace sampled;      ///< ZOH at T (C, D as continuous)
  std::vector<Root> poles, poles_sampled;
  std::vector<PbhTest> pbh;
  std::optional<std::vector<Complex>> transmission_zeros;  ///< only for a square system
  std::vector<std::pair<int, int>> pairs;                  ///< (input, output) of each frequency response
  std::vector<std::string> pair_names;                     ///< "tau1_theta1"
  std::vector<std::vector<Complex>> pair_zeros;
  std::vector<double> omega;                               ///< [rad/s], log-spaced
  std::vector<std::vector<Complex>> response, response_sampled;  ///< per pair on omega (sampled: NaN above π/T)
  std::string controller;                                  ///< empty for the open-loop arm
  std::optional<SampledLoop> loop;
  std::vector<Root> closed_loop_poles;
  double spectral_radius{NAN};                             ///< of the sampled closed loop (NaN without one)
  std::vector<BrokenLoop> loops;                           ///< broken at each plant input
  /// With a compensator that reads sensors (the Kalman filter): broken at each reading, the others closed.
  std::vector<BrokenLoop> output_loops;
  MimoMargin mimo_inputs, mimo_outputs;                    ///< MIMO disk margins and ‖S‖∞, ‖T‖∞ (outputs: with sensors)
  int compensator_states{0};                               ///< the compensator's own states (0: a static map)
  /// On `omega`: the plant's singular values σ_i(G(jω)) (continuous, descending), and with a controller
  /// σ̄ of the sampled S and T at the inputs and (through sensors) the outputs (NaN above π/T).
  std::vector<std::vector<double>> plant_sigma;
  std::vector<double> sigma_S_in, sigma_T_in, sigma_S_out, sigma_T_out;
  /// The sampled system's responses over `response_time` s (five times the closed loop's slowest time
  /// constant, within 0.5 .. 30 s; 2 s for the open-loop arm) to a unit torque step and to a unit impulse
  /// (1 N m s: 1/T over one hold) at each input: the open-loop arm, or with a controller the closed loop
  /// with the torque added to the controller's. Columns t, then <input>_<output> per pair.
  Table step, impulse;
  double response_time{0.0};
  std::vector<std::string> warnings;                       ///< uncontrollable / unobservable poles
  bool ok() const { return status == LinearizeStatus::kOk; }
};

/// @throws OptionError naming the option (outputs, bode, q, points, controller) and the value.
LinearizeReport linearize_problem(const Problem& problem, const LinearizeOptions& options);

}  // namespace flexarm
