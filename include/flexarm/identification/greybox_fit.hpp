#pragma once
#include <atomic>
#include <functional>
/// @file Grey-box output-error fit of the arm's physical parameters (identification/greybox_model.hpp)
/// with Ceres, by multiple shooting: the record is cut into segments of `segment_samples` samples, each
/// with its own initial state estimated; the residuals are the output errors of every sample (each
/// output divided by its standard deviation over the record) and the continuity gaps between a
/// segment's end and the next one's initial state (each state component divided by its spread, times
/// the weight of the current stage). Derivatives are exact: sensitivities through every RK4 stage from
/// the model's analytic ∂f/∂x and ∂f/∂p (or Jets through the templated model). Parameter bounds are Ceres
/// bounds. The covariance is that of the joined trajectory (the multiple-shooting Jacobian reduced by the
/// chain rule through the continuity blocks to the parameters and the first state; column-scaled, QR,
/// SVD); it is valid only for independent N(0, σ²) errors of the scaled outputs. docs/IDENTIFICATION.md.
#include <optional>
#include <string>
#include <vector>

#include "flexarm/identification/greybox_model.hpp"

namespace flexarm {

/// A uniformly sampled record: torques held over each sample.
struct GreyBoxData {
  double dt{0.0};
  Mat u;  ///< N x 2 joint torques [N m]
  Mat y;  ///< N x ny measured outputs
  std::vector<std::string> outputs;
};

struct GreyBoxFitOptions {
  int segment_samples{50};
  int substeps{0};  ///< RK4 steps per sample; 0: the fewest with h·ω_max ≤ 0.5
  /// Weights of the continuity residuals, in stages: each stage starts where the previous one ended
  /// (the last one is the fit's objective: large, so that the segments join and the estimate and its σ
  /// are the output-error ones; docs/IDENTIFICATION.md has the measurements).
  std::vector<double> continuity_weights{1.0, 30.0, 1000.0};
  int max_iterations{200};  ///< Levenberg–Marquardt iterations of the whole fit, all weight stages together
  unsigned threads{1};
  bool covariance{true};
  /// Ceres's linear solver: dense_qr | dense_schur | sparse_schur (the segment states are eliminable
  /// blocks): the Schur variants eliminate the segment states, the dense QR factors the whole Jacobian
  /// (bench_greybox times the three on the same estimates; docs/IDENTIFICATION.md).
  std::string linear_solver{"sparse_schur"};
  /// Called after every Levenberg–Marquardt iteration with the weight stage, the iteration's number in
  /// that stage (0: the stage's start) and its cost (a progress line; never changes the fit).
  std::function<void(int stage, int iteration, double cost)> on_iteration;
  /// Read at every iteration: once true, Ceres stops (the fit ends not converged; a caller's Ctrl-C).
  const std::atomic<bool>* stop{nullptr};
  /// analytic (sensitivities through RK4 from the model's analytic ∂f/∂x, ∂f/∂p) | jets (forward-mode
  /// Jets through the templated model: the reference the analytic ones are tested against).
  std::string derivatives{"analytic"};
  /// Warm start: the initial state of every segment (as GreyBoxFit::segment_states of a fit of the same
  /// record cut the same way). Empty: guessed from the outputs, then fitted segment by segment to their
  /// own samples with the parameters held at the start.
  std::vector<Vec> segment_states;
  /// The continuity residuals' state scale (GreyBoxFit::state_scale of the fit a warm start comes from,
  /// so that the objective is the same). Empty: the spread of the segments' states.
  Vec state_scale;
  /// Empty when the options can run; else the option, its value and what it must be, as
  /// "option linear_solver: 'x' is not dense_qr, dense_schur or sparse_schur".
  std::string invalid_reason() const;
};

struct GreyBoxFit {
  bool converged{false};
  std::string message;
  int iterations{0};
  double cost{0.0};  ///< ½ Σ residual² (scaled)
  double time_s{0.0};
  Vec values;        ///< parameter values (not scaled)
  Vec sigma;         ///< their formal σ (NaN when the covariance is refused)
  Mat correlation;   ///< of the parameters (empty when refused)
  std::string covariance_note;
  double scaled_condition{0.0};                ///< of the column-scaled Jacobian
  std::vector<std::string> weak_directions;    ///< the least determined parameter combinations, in words
  double residual_sigma{0.0};                  ///< of the scaled output errors
  Vec output_scale;                            ///< standard deviation of each output over the record
  std::vector<Vec> segment_states;             ///< initial state of every segment
  Vec state_scale;                             ///< each state component's scale in the continuity residuals
  int substeps{0};
  double max_continuity_gap{0.0};              ///< largest scaled continuity residual at the solution
  double continuity_weight{0.0};               ///< of the last stage (max_continuity_gap includes it)
};

/// RK4 substeps for a sample period: the fewest with h·ω_max ≤ 0.5.
int greybox_substeps(const GreyBoxModel& model, double dt);

GreyBoxFit fit_greybox(const GreyBoxModel& model, const GreyBoxData& data, const Vec& start,
                       const GreyBoxFitOptions& options = {});

/// The outputs of a free run from x0 (N x ny); nullopt if the inertia stops being positive definite.
std::optional<Mat> simulate_greybox(const GreyBoxModel& model, const Vec& values, const Vec& x0, const Mat& u,
                                    double dt, int substeps, const Mat& C);

/// The initial state that makes the free run fit the record best (output error, parameters fixed).
/// `guess`: where to start (e.g. the estimation fit's trajectory continued to the record's first sample);
/// empty: guessed from the outputs, then fitted on growing windows from the start.
Vec fit_greybox_initial_state(const GreyBoxModel& model, const Vec& values, const GreyBoxData& data, int substeps,
                              const Vec& guess = Vec());

/// A state guessed from the measured outputs at sample k: angles measured, rates by central
/// differences, each link's deflection put in its first mode.
Vec guess_greybox_state(const GreyBoxModel& model, const GreyBoxData& data, int k);

}  // namespace flexarm
