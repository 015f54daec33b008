#pragma once
/// @file Metrics of a run, computed from its log: tracking, vibration, effort, saturation, settling.
#include <optional>
#include <vector>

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

struct RunMetrics {
  SignalStats e1, e2, tip_defl1, tip_defl2, tau1, tau2;
  double saturated_time_s{0.0};
  std::vector<SegmentMetrics> segments;  ///< [0, first step), then one per payload step
};

/// `log` must have the simulator's columns t, e1, e2, tip_defl1, tip_defl2, tau1, tau2.
RunMetrics compute_metrics(const Table& log, const PayloadSchedule& schedule, double settling_band,
                           long saturated_samples, double control_period);

}  // namespace flexarm
