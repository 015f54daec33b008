#pragma once
/// @file The validation job behind `flexarm learn`: run each learner on a linear plant and check every
/// iterate against the Riccati solution of the *same* problem and against the model-based Newton
/// (Kleinman / Hewer) iterate from the same K0.
///
/// A continuous-time learner on a continuous plant is checked against the CARE (with the discount rate).
/// A discrete-time learner on a continuous plant learns the plant sampled with a zero-order hold at
/// sample_time (exact, matrix exponential) and the cost sum (x^T Q x + u^T R u) dt, discount
/// gamma = exp(-alpha dt): it is checked against that DARE, and the report says so.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "flexarm/core/status.hpp"
#include "flexarm/learning/learners.hpp"
#include "flexarm/riccati/riccati.hpp"

namespace flexarm {

/// Data from the TLFM instead of a linear plant: the arm of a problem file under the RL controller's
/// inner loop (which assumes the problem's payload) carrying payload_mass, outer loop K0 + probing.
struct TlfmSource {
  std::string problem;        ///< the TLFM problem file
  double payload_mass{NAN};  ///< [kg] what the arm carries (the reader fills in the problem's payload: no mismatch)
  double duration{10.0};      ///< [s] of recorded motion
  double period{0.01};        ///< [s] RL sampling period (a multiple of the problem's control period)
  double probing_std{0.5};    ///< [rad/s^2]
  /// "problem": the problem's trajectory; "hold": theta_d = 0 (regulation, no exogenous reference
  /// acceleration entering through the payload mismatch)
  std::string reference{"hold"};
};

/// Data from the TLFM on its modal state: the arm of a problem file carrying payload_mass, at rest at
/// the reference's start, under the joint PD of the problem (controllers.pd, as a 2 x 2nq gain) plus
/// Gaussian probing; the transitions of the true state or of the Kalman filter's estimate (the problem's
/// `sensors`), in the scaled coordinates of controllers.lqr's weights. The problem checked against is the
/// physics' sampled linearisation at payload_mass with the sampled cost (Q T, R T).
struct TlfmModalSource {
  std::string problem;
  double payload_mass{NAN};  ///< [kg] (the reader fills in the problem's payload)
  double duration{5.0};       ///< [s]
  double probing{0.02};       ///< probing std / torque limit
  std::string state{"true"};  ///< true | estimate
};
/// Data from a CSV log (one row per sample, consecutive rows are transitions); the file's A, B (discrete
/// time) are the nominal model checked against, Q, R, discount the cost.
struct CsvSource {
  std::string file;
  std::vector<std::string> states, inputs;  ///< column names of x and u
};

/// A learning problem: the plant and its LQ cost, the learners and their settings. Plain data.
struct LearnProblem {
  std::string name{"learn"};
  RiccatiProblem plant;     ///< domain, A, B, Q, R, discount_rate (continuous) or discount (discrete)
  double sample_time{0.001};  ///< [s] ZOH period for discrete-time learners on a continuous plant
  Mat K0;                   ///< initial gain (empty: computed from the model, and the report says so)
  Vec x0;                   ///< initial state (empty: ones)
  std::vector<LearnAlgorithm> algorithms;  ///< empty: the default for the plant's time domain
  LearnSettings settings;
  /// Coordinates of the discrete-time learners on a linear plant: auto (the learner's data in the
  /// scaled coordinates x~ = x / x_scale, u~ = u / u_scale chosen from the problem, below) or none.
  bool auto_scaling{true};
  /// Exploration of the continuous-time off-policy learner's behaviour (default: Jiang & Jiang's
  /// 100 sines per input, |w| <= 50 rad/s, integrated with CVODE).
  Exploration exploration{Exploration::Kind::kMultiSine, 1.0, 100, 50.0, 1};
  /// Probing noise of the discrete-time learners (default: i.i.d. Gaussian, std 1).
  Exploration probing{Exploration::Kind::kGaussian, 1.0, 100, 50.0, 1};
  std::uint64_t seed{1};
  /// Set when the data come from the TLFM: then `plant` is the nominal sampled error model
  /// (A = [I T I; 0 I], B = [T^2/2 I; T I], Q T, R T, gamma = exp(-alpha T)) and K0 the RL controller's.
  std::optional<TlfmSource> tlfm;
  std::optional<TlfmModalSource> tlfm_modal;
  std::optional<CsvSource> csv;
};

/// The default learner: off-policy ADP in continuous time, Q-learning (one batch) in discrete time —
/// model-free, least squares, every sample reused by every iteration.
LearnAlgorithm default_learn_algorithm(TimeDomain d);

/// Every iterate against the reference.
struct IterateCheck {
  /// ||P_l - P*|| / ||P*||, ||K_l - K*|| / ||K*|| (Frobenius); NaN when the reference failed (unknown,
  /// never 0: written as null, "unknown" or nan).
  double rel_err_P{NAN}, rel_err_K{NAN};
  double rel_dev_P{NAN}, rel_dev_K{NAN};  ///< against the model-based Newton iterate l (NaN: none)
  /// Recorded data: against Hewer's iterate l on the model identified from the same data (NaN: none).
  double rel_dev_P_identified{NAN}, rel_dev_K_identified{NAN};
  bool stabilizing{false};                ///< K_l stabilises the true plant (of the learner's problem)
};

/// How a learner's run is judged: ok (its last iterate within the job's tolerance of the reference),
/// reference_failed (the Riccati solution it is checked against failed), no_iterate (the learner produced
/// none) or not_reached (the last iterate is not within the tolerance, or the learner stopped early).
enum class LearnOutcome { kOk, kReferenceFailed, kNoIterate, kNotReached };
const char* to_string(LearnOutcome o);

struct LearnReport {
  LearnAlgorithm algorithm{};
  std::string problem_label;   ///< what the learner learned and is checked against, in words
  RiccatiProblem problem;      ///< that problem (continuous or sampled)
  RiccatiResult reference;     ///< its Riccati solution (P* = reference.X, K* = reference.K)
  Mat K0;
  std::vector<NewtonIterate> model_iterates;
  LearnTrace trace;
  std::vector<IterateCheck> checks;
  double rel_err_P{NAN}, rel_err_K{NAN};  ///< of the last iterate (NaN: unknown)
  std::optional<long> samples_to_1e3, samples_to_1e8;  ///< none: never reached
  double seconds_to_1e3{NAN}, seconds_to_1e8{NAN};
  /// The coordinates the learner ran in (empty: the problem's): Bryson's scales of the cost,
  /// u_scale = diag(R)^-1/2, x_scale = diag(Q)^-1/2 (a state Q does not weigh: its RMS under K0 driven
  /// by probing of the inputs' scale, the closed-loop Gramian's diagonal). Resets and probing are drawn
  /// in them; every iterate is mapped back before it is checked.
  Vec x_scale, u_scale;
  bool ok{false};        ///< learner ok, reference ok and the last iterate within 1e-8 of P*
  std::string verdict;   ///< in words, also when ok (what was reached, after how much)
  LearnOutcome outcome{LearnOutcome::kNotReached};
  /// The outcome's code, and the verdict as its message when not ok.
  Status status() const { return status_of(outcome, ok ? std::string() : verdict); }
  // Recorded data only (run_learning_on_data): the second reference, from (A, B) identified by least squares.
  bool identified{false};
  Mat A_id, B_id;
  double id_residual_rel{NAN};  ///< ||Xn - A_id X - B_id U|| / ||Xn - X||: the one-step fit of the increments
  RiccatiResult identified_reference;
  double rel_err_P_identified{NAN}, rel_err_K_identified{NAN};
};

struct LearnJob {
  std::vector<LearnReport> reports;
  std::vector<std::string> notes;  ///< e.g. "K0 was not given: computed from the model"
  /// ok when every learner is; else the first learner's that is not ("<algorithm>: <verdict>"), or
  /// no_learner.
  Status status() const;
};

/// @throws InputError for a malformed problem (sizes, a K0 that does not stabilise, too few samples for
/// the basis); a learner that stops or a reference that fails is a status in its report.
LearnJob run_learning(const LearnProblem& problem);

/// Data recorded from a plant the job cannot query (the TLFM's joint error dynamics, a CSV log):
/// x_{k+1} = Xn.col(k) followed x_k = X.col(k) under u_k = U.col(k).
struct RecordedData {
  std::string source;  ///< in words, for the report
  Mat X, U, Xn;
};

/// Q-learning (needs neither the model nor interaction) on recorded data, checked against two
/// references: the problem's DARE (the nominal model, lp.plant, discrete time) and the DARE of (A, B)
/// identified from the same data by least squares, x_{k+1} = A x_k + B u_k. `verdict` and `ok` refer
/// to the identified model, which is the error dynamics the plant really has (to the fit's residual).
/// @throws InputError for sizes that do not match or too few samples.
LearnJob run_learning_on_data(const LearnProblem& nominal, const RecordedData& data);

/// The unknowns of one policy evaluation of the algorithm (its regression's columns) for n states, m inputs.
int learn_unknowns(LearnAlgorithm a, int n, int m);

}  // namespace flexarm
