#pragma once
/// @file Excitation signals for identification experiments, per joint: a maximum-length PRBS, a
/// logarithmic chirp or a multisine, added to the controller's torque (an input the controllers do not
/// know: their Kalman filters treat it as disturbance) or to the joint reference (`excitation:` in a
/// problem file, problems/README.md).
///
///  * prbs: ±a, an m-sequence of an n-bit linear feedback shift register (period 2^n − 1 clocks), held for
///    clock_period; the seed picks the register's start, joint 2 runs the same sequence half a period
///    later (circular cross-correlation −1/(2^n − 1): the two inputs are as good as uncorrelated).
///  * chirp: a sin φ(τ), instantaneous frequency f0 (f1/f0)^(τ/D) from f0 to f1 over the duration D.
///  * multisine: lines at k/P inside the band (P the period), equal amplitudes a/√N (RMS a/√2, a sine's
///    of amplitude a) and seeded random phases; with both joints excited, joint 1 takes every other line
///    and joint 2 the ones between, so each line identifies one input.
/// The signal is zero before t_start and after t_start + duration.
#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "flexarm/core/types.hpp"
#include "flexarm/simulation/trajectory.hpp"

namespace flexarm {

enum class ExcitationType { kNone, kPrbs, kChirp, kMultisine };
enum class ExcitationTarget { kTorque, kReference };
const char* to_string(ExcitationType t);
const char* to_string(ExcitationTarget t);
/// "prbs" -> kPrbs, ...; false for a name that is none of them ("none" is kNone).
bool parse_excitation_type(const std::string& name, ExcitationType& out);
bool parse_excitation_target(const std::string& name, ExcitationTarget& out);

struct ExcitationSpec {
  static constexpr int kMinOrder = 3, kMaxOrder = 20;
  static constexpr std::size_t kMaxLines = 2000;
  ExcitationType type{ExcitationType::kNone};
  ExcitationTarget on{ExcitationTarget::kTorque};
  std::array<double, 2> amplitude{0.0, 0.0};   ///< per joint: [N m] on the torque, [deg] on the reference
  double t_start{0.0};                         ///< [s]
  double duration{0.0};                        ///< [s]; 0: to the end of the run
  std::array<double, 2> band_hz{0.1, 10.0};    ///< chirp: from, to; multisine: the lines inside [Hz]
  double clock_period{0.0};                    ///< prbs [s]; 0: the control period
  int order{10};                               ///< prbs: register length n
  double period{0.0};                          ///< multisine [s]; 0: the duration
  std::uint64_t seed{1};                       ///< prbs start and multisine phases

  bool active() const { return type != ExcitationType::kNone; }
  /// Empty if the spec fits a run of this control period and length, else the key and why (e.g.
  /// "band_hz: 600 Hz is above the Nyquist frequency 500 Hz of the 0.001 s control period").
  std::string invalid_reason(double control_period, double t_end) const;
};

/// The signal of a spec over one run.
class Excitation {
 public:
  /// @throws InputError with spec.invalid_reason() when the spec does not fit the run.
  Excitation(const ExcitationSpec& spec, double control_period, double t_end);
  const ExcitationSpec& spec() const { return spec_; }
  /// The signal at time t, per joint (units of the amplitude).
  Vec2 value(double t) const;
  /// The signal and its first two time derivatives (prbs: zero derivatives, a sequence of steps).
  std::array<Vec2, 3> value_with_derivatives(double t) const;
  /// The multisine's line frequencies per joint [Hz] (empty for the others).
  const std::vector<double>& lines(int joint) const { return lines_[static_cast<size_t>(joint)]; }
  /// The end of the excitation [s].
  double t_stop() const { return t_start_ + duration_; }

 private:
  ExcitationSpec spec_;
  double t_start_{0.0}, duration_{0.0}, clock_{0.0};
  std::vector<signed char> bits_;  ///< prbs: one period of ±1
  std::array<std::size_t, 2> shift_{0, 0};
  std::array<std::vector<double>, 2> lines_, phases_;
  std::array<double, 2> line_amplitude_{0.0, 0.0};
};

/// In words, e.g. "prbs on the torque: ±[0.2, 0.02] N m, order 12 (period 4095 clocks of 0.002 s = 8.19 s), from 0 s".
std::string describe(const ExcitationSpec& spec, double control_period);

/// One period of the m-sequence of an n-bit register (kMinOrder <= n <= kMaxOrder) as ±1, from the
/// register state `start` (1 .. 2^n − 1).
std::vector<signed char> m_sequence(int order, std::uint32_t start);

/// A reference with an excitation added (amplitudes in degrees); the move, if any, is the base's.
class ExcitedReference final : public ReferenceTrajectory {
 public:
  ExcitedReference(std::shared_ptr<const ReferenceTrajectory> base, std::shared_ptr<const Excitation> excitation);
  JointReference at(double t) const override;
  std::optional<JointMove> move() const override { return base_->move(); }

 private:
  std::shared_ptr<const ReferenceTrajectory> base_;
  std::shared_ptr<const Excitation> excitation_;
};

}  // namespace flexarm
