#include "flexarm/simulation/excitation.hpp"

#include <cmath>
#include <random>

#include <fmt/format.h>

#include "flexarm/core/error.hpp"

namespace flexarm {
namespace {

constexpr double kPi = 3.14159265358979323846;

/// Feedback taps (bit numbers from 1) of a maximal-length Fibonacci register of each order.
const std::vector<int>& taps(int order) {
  static const std::vector<std::vector<int>> table = {
      {},           {},           {},          {3, 2},       {4, 3},      {5, 3},           {6, 5},
      {7, 6},       {8, 6, 5, 4}, {9, 5},      {10, 7},      {11, 9},     {12, 6, 4, 1},    {13, 4, 3, 1},
      {14, 5, 3, 1}, {15, 14},    {16, 15, 13, 4}, {17, 14}, {18, 11},    {19, 6, 2, 1},    {20, 17}};
  return table.at(static_cast<size_t>(order));
}

/// A uniform draw in [0, 1) from the generator's 53 high bits (the same on every platform).
double unit(std::mt19937_64& g) { return static_cast<double>(g() >> 11) * 0x1.0p-53; }

bool is_whole_multiple(double x, double unit_period) {
  const double r = x / unit_period;
  return std::round(r) >= 1.0 && std::abs(r - std::round(r)) <= 1e-9 * std::max(1.0, r);
}

}  // namespace

const char* to_string(ExcitationType t) {
  switch (t) {
    case ExcitationType::kPrbs: return "prbs";
    case ExcitationType::kChirp: return "chirp";
    case ExcitationType::kMultisine: return "multisine";
    case ExcitationType::kNone: break;
  }
  return "none";
}

const char* to_string(ExcitationTarget t) { return t == ExcitationTarget::kReference ? "reference" : "torque"; }

bool parse_excitation_type(const std::string& name, ExcitationType& out) {
  for (auto t : {ExcitationType::kNone, ExcitationType::kPrbs, ExcitationType::kChirp, ExcitationType::kMultisine})
    if (name == to_string(t)) {
      out = t;
      return true;
    }
  return false;
}

bool parse_excitation_target(const std::string& name, ExcitationTarget& out) {
  for (auto t : {ExcitationTarget::kTorque, ExcitationTarget::kReference})
    if (name == to_string(t)) {
      out = t;
      return true;
    }
  return false;
}

std::string ExcitationSpec::invalid_reason(double control_period, double t_end) const {
  if (!active()) return {};
  for (size_t j = 0; j < 2; ++j)
    if (!std::isfinite(amplitude[j]) || amplitude[j] < 0)
      return fmt::format("amplitude: joint {}'s {} must be finite and >= 0", j + 1, amplitude[j]);
  if (amplitude[0] == 0 && amplitude[1] == 0) return "amplitude: both joints are 0: the excitation would excite nothing";
  if (!std::isfinite(t_start) || t_start < 0 || t_start >= t_end)
    return fmt::format("t_start: {} s must be >= 0 and before the end of the run at {} s", t_start, t_end);
  if (!std::isfinite(duration) || duration < 0) return fmt::format("duration: {} s must be >= 0", duration);
  const double nyquist = 0.5 / control_period;
  if (type == ExcitationType::kPrbs) {
    if (order < kMinOrder || order > kMaxOrder)
      return fmt::format("order: {} must be from {} to {} (a period of 2^order - 1 clocks)", order, kMinOrder, kMaxOrder);
    const double clock = clock_period > 0 ? clock_period : control_period;
    if (!std::isfinite(clock_period) || clock_period < 0 || !is_whole_multiple(clock, control_period))
      return fmt::format("clock_period: {} s must be a whole multiple of the control period {} s (0: the control period)",
                         clock_period, control_period);
    return {};
  }
  const double f0 = band_hz[0], f1 = band_hz[1];
  if (!std::isfinite(f0) || !std::isfinite(f1) || f0 <= 0 || f1 <= f0)
    return fmt::format("band_hz: [{}, {}] must be two frequencies 0 < from < to [Hz]", f0, f1);
  if (f1 > nyquist)
    return fmt::format("band_hz: {} Hz is above the Nyquist frequency {} Hz of the {} s control period", f1, nyquist,
                       control_period);
  if (type == ExcitationType::kMultisine) {
    const double D = duration > 0 ? duration : t_end - t_start;
    const double P = period > 0 ? period : D;
    if (!std::isfinite(period) || period < 0) return fmt::format("period: {} s must be > 0 (0: the duration)", period);
    const double first = std::ceil(f0 * P - 1e-9), last = std::floor(f1 * P + 1e-9);
    if (last < first || last < 1)
      return fmt::format("period: no line k/{} Hz lies inside band_hz [{}, {}]: lengthen the period or widen the band", P,
                         f0, f1);
    if (last - std::max(first, 1.0) + 1 > static_cast<double>(kMaxLines))
      return fmt::format("period: {} s puts {} lines inside band_hz [{}, {}]: at most {} (shorten the period)", P,
                         last - std::max(first, 1.0) + 1, f0, f1, kMaxLines);
  }
  return {};
}

std::string describe(const ExcitationSpec& e, double control_period) {
  if (!e.active()) return "none";
  const bool torque = e.on == ExcitationTarget::kTorque;
  std::string s = fmt::format("{} on the {}: {}[{}, {}] {}", to_string(e.type), to_string(e.on),
                              e.type == ExcitationType::kPrbs ? "±" : "", e.amplitude[0], e.amplitude[1],
                              torque ? "N m" : "deg");
  if (e.type == ExcitationType::kPrbs) {
    const double clock = e.clock_period > 0 ? e.clock_period : control_period;
    const long n = (1L << e.order) - 1;
    s += fmt::format(", order {} (period {} clocks of {} s = {:.4g} s)", e.order, n, clock, static_cast<double>(n) * clock);
  } else {
    s += fmt::format(", {} .. {} Hz", e.band_hz[0], e.band_hz[1]);
    if (e.type == ExcitationType::kMultisine && e.period > 0) s += fmt::format(", period {} s", e.period);
  }
  s += fmt::format(", from {} s", e.t_start);
  if (e.duration > 0) s += fmt::format(" for {} s", e.duration);
  return s;
}

std::vector<signed char> m_sequence(int order, std::uint32_t start) {
  if (order < ExcitationSpec::kMinOrder || order > ExcitationSpec::kMaxOrder)
    throw InputError(fmt::format("m-sequence order {} outside {}..{}", order, ExcitationSpec::kMinOrder,
                                 ExcitationSpec::kMaxOrder));
  const std::uint32_t mask = (1u << order) - 1u;
  std::uint32_t s = start & mask;
  if (s == 0) throw InputError("m-sequence: the register's start state must not be 0");
  std::vector<signed char> out(mask);
  const auto& t = taps(order);
  for (auto& b : out) {
    std::uint32_t fb = 0;
    for (int tap : t) fb ^= (s >> (tap - 1)) & 1u;
    s = ((s << 1) | fb) & mask;
    b = fb ? 1 : -1;
  }
  return out;
}

Excitation::Excitation(const ExcitationSpec& spec, double control_period, double t_end) : spec_(spec) {
  if (auto why = spec.invalid_reason(control_period, t_end); !why.empty()) throw InputError("excitation." + why);
  t_start_ = spec.t_start;
  duration_ = spec.duration > 0 ? spec.duration : t_end - spec.t_start;
  if (!spec.active()) return;
  if (spec.type == ExcitationType::kPrbs) {
    clock_ = spec.clock_period > 0 ? spec.clock_period : control_period;
    const std::uint32_t n = (1u << spec.order) - 1u;
    bits_ = m_sequence(spec.order, static_cast<std::uint32_t>(spec.seed % n) + 1u);
    shift_ = {0, n / 2};
  } else if (spec.type == ExcitationType::kMultisine) {
    const double P = spec.period > 0 ? spec.period : duration_;
    const double first = std::max(1.0, std::ceil(spec.band_hz[0] * P - 1e-9));
    const double last = std::floor(spec.band_hz[1] * P + 1e-9);
    const bool both = spec.amplitude[0] > 0 && spec.amplitude[1] > 0;
    std::mt19937_64 g(spec.seed ^ 0x6d756c7469ULL);
    for (double k = first; k <= last; k += 1.0) {
      const size_t i = static_cast<size_t>(k - first);
      const double phase = 2 * kPi * unit(g);
      for (size_t j = 0; j < 2; ++j)
        if (spec.amplitude[j] > 0 && (!both || i % 2 == j)) {
          lines_[j].push_back(k / P);
          phases_[j].push_back(phase);
        }
    }
    for (size_t j = 0; j < 2; ++j)
      if (!lines_[j].empty()) line_amplitude_[j] = spec.amplitude[j] / std::sqrt(static_cast<double>(lines_[j].size()));
  }
}

std::array<Vec2, 3> Excitation::value_with_derivatives(double t) const {
  std::array<Vec2, 3> out{Vec2::Zero(), Vec2::Zero(), Vec2::Zero()};
  const double tau = t - t_start_;
  if (!spec_.active() || tau < 0 || tau >= duration_) return out;
  const auto& a = spec_.amplitude;
  switch (spec_.type) {
    case ExcitationType::kPrbs: {
      const auto k = static_cast<std::size_t>(std::floor(tau / clock_ + 1e-9));
      for (size_t j = 0; j < 2; ++j) out[0](static_cast<Eigen::Index>(j)) = a[j] * bits_[(k + shift_[j]) % bits_.size()];
      break;
    }
    case ExcitationType::kChirp: {
      const double f0 = spec_.band_hz[0], r = std::log(spec_.band_hz[1] / f0) / duration_;
      const double grow = std::exp(r * tau);
      const double phase = 2 * kPi * f0 * (grow - 1) / r, w = 2 * kPi * f0 * grow, wdot = w * r;
      for (Eigen::Index j = 0; j < 2; ++j) {
        const double aj = a[static_cast<size_t>(j)];
        out[0](j) = aj * std::sin(phase);
        out[1](j) = aj * w * std::cos(phase);
        out[2](j) = aj * (wdot * std::cos(phase) - w * w * std::sin(phase));
      }
      break;
    }
    case ExcitationType::kMultisine:
      for (size_t j = 0; j < 2; ++j) {
        const auto jj = static_cast<Eigen::Index>(j);
        for (size_t i = 0; i < lines_[j].size(); ++i) {
          const double w = 2 * kPi * lines_[j][i], ph = w * tau + phases_[j][i];
          out[0](jj) += line_amplitude_[j] * std::sin(ph);
          out[1](jj) += line_amplitude_[j] * w * std::cos(ph);
          out[2](jj) -= line_amplitude_[j] * w * w * std::sin(ph);
        }
      }
      break;
    case ExcitationType::kNone: break;
  }
  return out;
}

Vec2 Excitation::value(double t) const {
  if (spec_.type != ExcitationType::kMultisine) return value_with_derivatives(t)[0];
  Vec2 out = Vec2::Zero();  // the multisine without its derivatives (a third of the work)
  const double tau = t - t_start_;
  if (tau < 0 || tau >= duration_) return out;
  for (size_t j = 0; j < 2; ++j)
    for (size_t i = 0; i < lines_[j].size(); ++i)
      out(static_cast<Eigen::Index>(j)) += line_amplitude_[j] * std::sin(2 * kPi * lines_[j][i] * tau + phases_[j][i]);
  return out;
}

ExcitedReference::ExcitedReference(std::shared_ptr<const ReferenceTrajectory> base,
                                   std::shared_ptr<const Excitation> excitation)
    : base_(std::move(base)), excitation_(std::move(excitation)) {}

JointReference ExcitedReference::at(double t) const {
  JointReference r = base_->at(t);
  const auto e = excitation_->value_with_derivatives(t);
  constexpr double kDeg = kPi / 180.0;
  r.pos += kDeg * e[0];
  r.vel += kDeg * e[1];
  r.acc += kDeg * e[2];
  return r;
}

}  // namespace flexarm
