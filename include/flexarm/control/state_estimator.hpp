#pragma once
/// @file The modal state a state-feedback controller acts on: the true state (`ideal`), or the
/// steady-state Kalman filter of the sampled linearisation from noisy sensors (control/sensors.hpp).
///
/// Filter (deviations from the expansion point x_lin, torque u):
///   correct  x^_k|k   = x^_k|k-1 + L (y_k - C x^_k|k-1),     L = P C^T (C P C^T + V)^-1,
///   predict  x^_k+1|k = Ad x^_k|k + Bd u_k,
/// P the prior covariance from the filter DARE (riccati area, the dual problem (Ad^T, C^T, W, V)),
/// W = Bd diag(torque_noise^2) Bd^T + diag((state_noise_fraction x_scale)^2), V = diag(effective_std^2) (noise and quantisation).
/// The measurement noise is drawn from the run's seed. The torque used in the prediction is the one the
/// actuator applies (clipped at its limit, as the simulator does).
#include <cstdint>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "flexarm/control/sensors.hpp"
#include "flexarm/riccati/riccati.hpp"
#include "flexarm/simulation/controller.hpp"

namespace flexarm {

class StateEstimator {
 public:
  /// @param Ad, Bd the filter's sampled model; x_lin its expansion point; x_scale the LQR scales;
  ///   torque_limits for the clipping of the predicted input; extra_torque_std added to the spec's torque
  ///   noise (a learning controller's probing).
  /// @throws InputError when a mode is unobservable (named) or the filter DARE has no solution.
  StateEstimator(const ArmModel& model, const SensorSpec& spec, const Mat& Ad, const Mat& Bd, const Vec& x_lin,
                 const Vec& x_scale, const Vec2& torque_limits, double T, std::uint64_t seed,
                 const Vec2& extra_torque_std = Vec2::Zero());
  void reset();
  /// The estimate of the state at this sample from the true state x (measured with noise).
  const Vec& update(const Eigen::Ref<const Vec>& x);
  /// After the torque of this sample is known.
  void predict(const Vec2& tau);
  /// Replaces the filter's model (and re-solves its DARE); false (model unchanged) if that fails.
  bool set_model(const Mat& Ad, const Mat& Bd);
  /// The steady-state filter this estimator would run on a model with transition matrix Ad (its sensors
  /// and noise covariances, W as built at construction): gain L and innovation covariance S = C P C^T + V;
  /// false with the reason if its DARE fails.
  bool filter_for(const Mat& Ad, Mat& L, Mat& S, std::string& why) const;
  /// The last update's measurement y (deviations from the expansion point; empty when ideal).
  const Vec& measurement() const { return y_; }
  /// The last update's prior x^_k|k-1 (deviation from the expansion point), before the correction.
  const Vec& prior() const { return xprior_; }
  bool ideal() const { return spec_.ideal(); }
  /// The filter and the gain u = −K x̂ (deviations) as one compensator from the readings (empty when
  /// ideal): with ξ the prior x̂⁻, x̂ = (I − L C) ξ + L y, u = −K x̂, ξ⁺ = Ad x̂ + Bd u:
  ///   A = (Ad − Bd K)(I − L C), B = (Ad − Bd K) L, C = −K (I − L C), D = −K L.
  std::optional<LinearCompensator> compensator(const Mat& K) const;
  /// Whether the controller's log carries the readings (a filter with sensors.log on).
  bool logs_measurements() const { return !spec_.ideal() && spec_.log; }
  /// The log columns of the readings (measurement_columns; empty unless logs_measurements()).
  std::vector<std::string> measurement_names() const;
  /// Appends the last update's readings (absolute) to a log row, as many as measurement_names().
  void append_measurement(std::vector<double>& out) const;
  const SensorModel& sensors() const { return sensors_; }
  const Mat& gain() const { return L_; }
  /// The filter's sampled model (empty when ideal).
  const Mat& model_A() const { return Ad_; }
  const Mat& model_B() const { return Bd_; }
  const Mat& covariance() const { return P_; }
  /// Estimation error of the last update against the true state (for the logs).
  const Vec& error() const { return err_; }

 private:
  bool design(const Mat& Ad, const Mat& Bd, std::string& why);
  bool solve_filter(const Mat& Ad, Mat& P, Mat& L, Mat& S, std::string& why) const;
  SensorSpec spec_;
  SensorModel sensors_;
  Mat Ad_, Bd_, W_, L_, P_;
  Vec x_lin_, x_scale_, xhat_, xprior_, y_, err_;
  Vec2 limits_;
  std::uint64_t seed_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
};

}  // namespace flexarm
