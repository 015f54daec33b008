#include "flexarm/analysis/loop_margins.hpp"

#include <algorithm>
#include <cmath>
#include <functional>

#include <Eigen/Eigenvalues>
#include <fmt/format.h>

#include "flexarm/core/error.hpp"

namespace flexarm {
namespace {

/// Bisection of a sign change of f on [a, b] (f(a), f(b) of opposite signs), to 1e-13 relative in ω.
double bisect(const std::function<double(double)>& f, double a, double b) {
  double fa = f(a);
  for (int i = 0; i < 200 && (b - a) > 1e-13 * b; ++i) {
    const double m = 0.5 * (a + b), fm = f(m);
    if ((fm < 0) == (fa < 0)) {
      a = m;
      fa = fm;
    } else {
      b = m;
    }
  }
  return 0.5 * (a + b);
}

double wrap_degrees(double d) {
  while (d > 180.0) d -= 360.0;
  while (d <= -180.0) d += 360.0;
  return d;
}

}  // namespace

double decibels(double factor) { return 20.0 * std::log10(factor); }

LoopMargins loop_margins(const StateSpace& loop, int points) {
  if (loop.nu() != 1 || loop.ny() != 1)
    throw InputError(fmt::format("loop margins need a single loop (1 input, 1 output), got {} x {}", loop.ny(), loop.nu()));
  LoopMargins m;
  // The closed loop u = -y: x' = (A - B (1 + D)^-1 C) x.
  const double d = loop.D(0, 0);
  if (std::abs(1.0 + d) < 1e-14) {
    m.note = "1 + D = 0: the loop is not well posed";
    return m;
  }
  const Mat Acl = loop.A - loop.B * loop.C / (1.0 + d);
  const Eigen::VectorXcd ev = Acl.eigenvalues();
  m.closed_loop_stable = loop.discrete() ? (ev.size() == 0 || ev.cwiseAbs().maxCoeff() < 1.0)
                                         : (ev.size() == 0 || ev.real().maxCoeff() < 0.0);
  auto L = [&](double w) { return frequency_response(loop, w)(0, 0); };
  const auto [lo, hi] = frequency_range(loop);
  const std::vector<double> w = log_frequencies(lo, hi, points);
  std::vector<Complex> g(w.size());
  for (size_t k = 0; k < w.size(); ++k) g[k] = L(w[k]);

  auto im = [&](double x) { return L(x).imag(); };
  auto mag = [&](double x) { return std::abs(L(x)) - 1.0; };
  for (size_t k = 0; k + 1 < w.size(); ++k) {
    const Complex a = g[k], b = g[k + 1];
    // Phase crossover: Im L changes sign with Re L < 0. Across an undamped pole Im L also changes sign
    // (through infinity): there |L| at the refined point is far above the bracket's, and it is no crossover.
    if ((a.imag() < 0) != (b.imag() < 0) && (a.real() < 0 || b.real() < 0)) {
      const double x = bisect(im, w[k], w[k + 1]);
      const Complex v = L(x);
      if (v.real() < 0 && std::abs(v) <= 10 * std::max(std::abs(a), std::abs(b)) && std::abs(v) > 0)
        m.phase_crossovers.push_back({x, 1.0 / std::abs(v)});
    }
    if ((std::abs(a) < 1) != (std::abs(b) < 1)) {
      const double x = bisect(mag, w[k], w[k + 1]);
      m.gain_crossovers.push_back({x, wrap_degrees(180.0 + std::arg(L(x)) * 180.0 / M_PI)});
    }
  }
  // A sampled loop is real at the Nyquist frequency: a phase crossover exactly at the grid's end.
  if (loop.discrete()) {
    const Complex v = g.back();
    if (std::abs(v.imag()) <= 1e-9 * std::abs(v) && v.real() < 0) m.phase_crossovers.push_back({w.back(), 1.0 / std::abs(v)});
  }
  for (const auto& c : m.phase_crossovers)
    if (!m.gain_margin || std::abs(decibels(c.margin)) < std::abs(decibels(m.gain_margin->margin))) m.gain_margin = c;
  for (const auto& c : m.gain_crossovers)
    if (!m.phase_margin || std::abs(c.margin) < std::abs(m.phase_margin->margin)) m.phase_margin = c;
  if (!m.gain_margin) m.note += "no phase crossover in the frequency range (gain margin infinite); ";
  if (!m.phase_margin) m.note += "|L| never crosses 1 in the frequency range (no phase margin); ";

  // Disk margin: the peak of |S - 1/2| on the grid, refined by golden section in log ω.
  if (!m.closed_loop_stable) {
    m.note += "the closed loop is unstable: disk margin 0";
    return m;
  }
  auto dev = [&](double x) {
    const Complex l = L(x);
    return std::abs((1.0 - l) / (2.0 * (1.0 + l)));
  };
  size_t best = 0;
  std::vector<double> dv(w.size());
  for (size_t k = 0; k < w.size(); ++k) {
    dv[k] = std::abs((1.0 - g[k]) / (2.0 * (1.0 + g[k])));
    if (dv[k] > dv[best]) best = k;
  }
  double a = std::log(w[best > 0 ? best - 1 : 0]), b = std::log(w[std::min(best + 1, w.size() - 1)]);
  const double phi = 0.5 * (std::sqrt(5.0) - 1.0);
  for (int i = 0; i < 100 && b - a > 1e-12; ++i) {
    const double c = b - phi * (b - a), e = a + phi * (b - a);
    if (dev(std::exp(c)) > dev(std::exp(e))) b = e; else a = c;
  }
  double peak = dev(std::exp(0.5 * (a + b))), where = std::exp(0.5 * (a + b));
  if (dv[best] > peak) peak = dv[best], where = w[best];
  // The grid ends at the sampled loop's Nyquist frequency, or a decade above the continuous loop's
  // fastest pole (where S is near its limit 1/(1 + D)).
  m.disk_alpha = 1.0 / peak;
  m.disk_omega = where;
  if (m.disk_alpha < 2.0) {
    m.disk_gain_low = (2.0 - m.disk_alpha) / (2.0 + m.disk_alpha);
    m.disk_gain_high = (2.0 + m.disk_alpha) / (2.0 - m.disk_alpha);
  } else {
    m.disk_gain_low = 0.0;
    m.disk_gain_high = std::numeric_limits<double>::infinity();
  }
  m.disk_phase_deg = 2.0 * std::atan(m.disk_alpha / 2.0) * 180.0 / M_PI;
  return m;
}

}  // namespace flexarm
