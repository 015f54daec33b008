#pragma once
/// @file A user's linear compensator on the rig's readings (`controllers.statespace`): discrete at the
/// control period, on the error of chosen sensor readings against the reference's,
///   e[k] = C_y x_ref[k] − y[k],   ξ[k+1] = A ξ[k] + B e[k],   τ[k] = C ξ[k] + D e[k],
/// y the readings of control/sensors.hpp (noise and quantisation drawn from the run's seed, the same way
/// and in the same order as the Kalman filter draws them), x_ref the reference's joint angles and rates
/// with zero deflections. An optional notch per torque, N(s) = (s² + ω²)/(s² + 2ζωs + ω²) by Tustin with
/// the frequency prewarped (so the discrete notch is exactly at ω), follows the compensator.
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "flexarm/control/sensors.hpp"
#include "flexarm/simulation/controller.hpp"

namespace flexarm {

/// A discrete linear system as its four matrices.
struct DiscreteSystem {
  Mat A, B, C, D;
};

/// The Tustin notch of one channel at `frequency_hz` with damping `zeta` (the notch's width), sampled
/// at T; frequency_hz below the Nyquist frequency. @throws InputError otherwise.
DiscreteSystem tustin_notch(double frequency_hz, double zeta, double T);

/// The series connection `first` then `second` (second's inputs are first's outputs).
DiscreteSystem in_series(const DiscreteSystem& first, const DiscreteSystem& second);

class StateSpaceController final : public Controller {
 public:
  /// @param readings the sensors read (their rows of C, noise, resolution, names); @param law the
  ///   compensator on the error (notch included), 2 outputs, readings.size() inputs; @throws InputError
  ///   for sizes that do not fit.
  StateSpaceController(const ArmModel& model, SensorModel readings, DiscreteSystem law, std::uint64_t seed, bool log_readings);
  void reset() override;
  Vec2 torque(double t, const Eigen::Ref<const Vec>& x, const JointReference& ref, double dt) override;
  std::string name() const override { return "statespace"; }
  /// The readings it took (meas_…) when logging them.
  std::vector<std::string> internal_names() const override;
  void internals(std::vector<double>& out) const override;
  /// Its linear dynamics from the readings (u = −(the law) on +y): exact.
  std::optional<LinearCompensator> linear_compensator() const override;
  const DiscreteSystem& law() const { return law_; }

 private:
  const ArmModel& model_;
  SensorModel readings_;
  DiscreteSystem law_;
  std::uint64_t seed_;
  bool log_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  Vec xi_, y_, x_ref_;
};

}  // namespace flexarm
