#pragma once
/// @file Metrics of a run, computed from its log: tracking, vibration, effort, saturation, settling.
#include <array>
#include <optional>
#include <vector>

#include "flexarm/simulation/trajectory.hpp"
#include "flexarm/core/table.hpp"
#include "flexarm/model/payload_schedule.hpp"

namespace flexarm {

struct SignalStats {
  double rms{0.0}, max_abs{0.0};
};

/// Tracking over one time segment [t_begin, t_end).
struct SegmentMetrics {
  double t_begin{0.0}, t_end{0.0};
  SignalStats e1, e2;
  /// Time from t_begin until both |e_i| stay within the band for the rest of the segment; nullopt if
  /// they never do.
  std::optional<double> settling_time;
};

/// The step response of a point-to-point move, per joint i with Δ_i = to_i − from_i ≠ 0 (a joint that
/// does not move has no overshoot or rise time: nullopt), times from the move's start t_start:
///  * overshoot [%]: max over t ≥ t_start of (θ_i − to_i)·sign(Δ_i) / |Δ_i| · 100, at least 0;
///  * rise time [s]: from the first crossing of 10 % of Δ_i to the first crossing of 90 %;
///  * settling time [s]: until |θ_i − to_i| stays within 2 % of |Δ_i| for the rest of the run (the band
///    of the largest Δ for a joint that does not move); nullopt if it never does;
/// and the residual vibration: the rms of √(w1e² + w2e²) [m] after the move ends (t ≥ t_start + duration).
struct MoveMetrics {
  std::array<std::optional<double>, 2> overshoot_pct, rise_time, settling_time;
  double residual_vibration{0.0};
};

struct RunMetrics {
  SignalStats e1, e2, tip_defl1, tip_defl2, tau1, tau2;
  double saturated_time_s{0.0};
  std::vector<SegmentMetrics> segments;  ///< [0, first step), then one per payload step
  std::optional<MoveMetrics> move;       ///< for a move reference
};

/// `log` must have the simulator's columns t, e1, e2, tip_defl1, tip_defl2, tau1, tau2 (and theta1,
/// theta2 for a move). `move`: the reference's move, if it is one.
RunMetrics compute_metrics(const Table& log, const PayloadSchedule& schedule, double settling_band,
                           long saturated_samples, double control_period,
                           const std::optional<JointMove>& move = std::nullopt);

/// The step-response metrics of a move alone.
MoveMetrics compute_move_metrics(const Table& log, const JointMove& move);

}  // namespace flexarm
