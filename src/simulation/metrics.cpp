#include "flexarm/simulation/metrics.hpp"

#include <cmath>

namespace flexarm {
namespace {

SignalStats stats(const std::vector<double>& v, size_t a, size_t b) {
  SignalStats s;
  if (b <= a) return s;
  double sum = 0.0;
  for (size_t i = a; i < b; ++i) {
    sum += v[i] * v[i];
    s.max_abs = std::max(s.max_abs, std::abs(v[i]));
  }
  s.rms = std::sqrt(sum / static_cast<double>(b - a));
  return s;
}

}  // namespace

MoveMetrics compute_move_metrics(const Table& log, const JointMove& move) {
  MoveMetrics m;
  const auto t = log.values("t");
  const std::array<std::vector<double>, 2> th = {log.values("theta1"), log.values("theta2")};
  const auto w1 = log.values("tip_defl1"), w2 = log.values("tip_defl2");
  const size_t N = t.size();
  const Vec2 delta = move.to - move.from;
  const double largest = delta.cwiseAbs().maxCoeff();
  for (int i = 0; i < 2; ++i) {
    const auto k = static_cast<size_t>(i);
    const double d = delta(i), band = 0.02 * (d != 0.0 ? std::abs(d) : largest);
    long last_out = -1;
    bool seen = false;
    for (size_t j = 0; j < N; ++j) {
      if (t[j] < move.t_start) continue;
      seen = true;
      if (std::abs(th[k][j] - move.to(i)) > band) last_out = static_cast<long>(j);
    }
    if (seen && static_cast<size_t>(last_out + 1) < N) m.settling_time[k] = t[static_cast<size_t>(last_out + 1)] - move.t_start;
    if (last_out < 0 && seen) m.settling_time[k] = 0.0;
    if (d == 0.0) continue;
    double over = 0.0;
    std::optional<double> t10, t90;
    for (size_t j = 0; j < N; ++j) {
      if (t[j] < move.t_start) continue;
      const double progress = (th[k][j] - move.from(i)) / d;  // 0 at the start, 1 at the target
      over = std::max(over, (progress - 1.0) * 100.0);
      if (!t10 && progress >= 0.1) t10 = t[j];
      if (!t90 && progress >= 0.9) t90 = t[j];
    }
    if (seen) m.overshoot_pct[k] = over;
    if (t10 && t90) m.rise_time[k] = *t90 - *t10;
  }
  double sum = 0.0;
  size_t count = 0;
  for (size_t j = 0; j < N; ++j)
    if (t[j] >= move.t_start + move.duration) {
      sum += w1[j] * w1[j] + w2[j] * w2[j];
      ++count;
    }
  m.residual_vibration = count ? std::sqrt(sum / static_cast<double>(count)) : std::nan("");  // the run stopped before
  return m;
}

RunMetrics compute_metrics(const Table& log, const PayloadSchedule& schedule, double band, long saturated_samples,
                           double control_period, const std::optional<JointMove>& move) {
  RunMetrics m;
  const auto t = log.values("t"), e1 = log.values("e1"), e2 = log.values("e2");
  const size_t N = t.size();
  m.e1 = stats(e1, 0, N);
  m.e2 = stats(e2, 0, N);
  m.tip_defl1 = stats(log.values("tip_defl1"), 0, N);
  m.tip_defl2 = stats(log.values("tip_defl2"), 0, N);
  m.tau1 = stats(log.values("tau1"), 0, N);
  m.tau2 = stats(log.values("tau2"), 0, N);
  m.saturated_time_s = static_cast<double>(saturated_samples) * control_period;
  if (N == 0) return m;
  if (move) m.move = compute_move_metrics(log, *move);
  std::vector<double> cuts = {t.front()};
  for (const auto& s : schedule.steps())
    if (s.t > t.front() && s.t < t.back()) cuts.push_back(s.t);
  cuts.push_back(t.back() + 1e-12);
  for (size_t k = 0; k + 1 < cuts.size(); ++k) {
    SegmentMetrics seg;
    seg.t_begin = cuts[k];
    seg.t_end = std::min(cuts[k + 1], t.back());
    size_t a = 0;
    while (a < N && t[a] < cuts[k]) ++a;
    size_t b = a;
    while (b < N && t[b] < cuts[k + 1]) ++b;
    seg.e1 = stats(e1, a, b);
    seg.e2 = stats(e2, a, b);
    // settling: the last sample outside the band, then the next one is where it settled
    long last_out = -1;
    for (size_t i = a; i < b; ++i)
      if (std::abs(e1[i]) > band || std::abs(e2[i]) > band) last_out = static_cast<long>(i);
    if (last_out < 0) {
      seg.settling_time = 0.0;
    } else if (static_cast<size_t>(last_out) + 1 < b) {
      seg.settling_time = t[static_cast<size_t>(last_out) + 1] - cuts[k];
    }
    m.segments.push_back(seg);
  }
  return m;
}

}  // namespace flexarm
