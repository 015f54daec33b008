#pragma once
/// @file Stability margins of a single loop L (continuous or sampled, in negative feedback: the loop
/// closes as u = −y, closed loop 1/(1 + L)): the classical gain and phase margins at every crossover
/// and the balanced disk margin (Blight, Dailey & Gangsaas 1994; Seiler, Packard & Gahinet 2020):
///   α = 1 / max_ω |S − 1/2|,  S = 1/(1 + L),
/// the loop tolerating any simultaneous gain f ∈ [(2 − α)/(2 + α), (2 + α)/(2 − α)] and phase
/// ±2 atan(α/2) — MATLAB's diskmargin(L) with its default skew 0.
#include <optional>
#include <string>
#include <vector>

#include "flexarm/analysis/linear_system.hpp"

namespace flexarm {

struct Crossover {
  double omega{0.0};   ///< [rad/s]
  double margin{0.0};  ///< gain margin as a factor (phase crossover), or phase margin [deg] (gain crossover)
};

struct LoopMargins {
  bool closed_loop_stable{false};
  std::vector<Crossover> phase_crossovers;  ///< ∠L = −180°: the gain factor that destabilises, 1/|L|
  std::vector<Crossover> gain_crossovers;   ///< |L| = 1: the phase margin 180° + ∠L, in (−180, 180]
  std::optional<Crossover> gain_margin;     ///< the phase crossover whose factor is nearest 1 (in dB)
  std::optional<Crossover> phase_margin;    ///< the gain crossover of smallest |margin|
  double disk_alpha{0.0};                   ///< 0 when the closed loop is unstable
  double disk_omega{0.0};                   ///< where |S − 1/2| peaks [rad/s]
  double disk_gain_low{1.0}, disk_gain_high{1.0};  ///< factors
  double disk_phase_deg{0.0};
  std::string note;  ///< why a margin is absent
};

/// The margins of the SISO loop `loop` (nu = ny = 1), found on a log grid of `points` frequencies over
/// frequency_range() (to the Nyquist frequency for a sampled loop, whose end point is checked exactly)
/// and refined by bisection (crossovers) and golden section (the disk margin's peak).
/// @throws InputError for a loop that is not SISO.
LoopMargins loop_margins(const StateSpace& loop, int points = 4000);

/// 20 log10 of a factor.
double decibels(double factor);

}  // namespace flexarm
