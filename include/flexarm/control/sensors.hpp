#pragma once
/// @file What the state-feedback controllers measure: joint encoders, root strain gauges and (optional)
/// tip deflection sensors, each with white Gaussian noise, y = C x + v, v ~ N(0, diag(noise_std^2)).
///
///  * encoder i: theta_i [rad];
///  * strain gauge at the root of link i: the root curvature w_i''(0) = sum_j phi_ij''(0) delta_ij
///    [1/m] (a gauge at distance t/2 from the neutral axis reads the strain (t/2) w''(0): calibrated to
///    curvature, its noise is given in 1/m);
///  * tip sensor of link i: w_ie = sum_j phi_ij(l_i) delta_ij [m].
/// Default: the Quanser rig — encoders and root strain gauges on both links.
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "flexarm/core/table.hpp"
#include "flexarm/core/types.hpp"
#include "flexarm/model/arm_model.hpp"

namespace flexarm {

struct SensorSpec {
  std::string estimator{"kalman"};  ///< kalman | ideal (the controller sees the true state)
  bool encoders{true};
  double encoder_noise{4.43e-4};  ///< [rad]: the quantisation of 4096 counts/rev, (2 pi / 4096) / sqrt(12)
  bool strain{true};
  double strain_noise{1e-3};      ///< [1/m]: ~0.04 mm of equivalent static tip deflection on link 1
  bool tip{false};
  double tip_noise{1e-4};         ///< [m]
  /// Kalman filter design: the torque disturbance it expects [N m] (per joint; the probing of a
  /// learning controller is added to it) and a state noise, per state, as a fraction of the LQR
  /// scales per sample (model error; keeps every mode's covariance bounded).
  std::array<double, 2> torque_noise{0.05, 0.005};
  double state_noise_fraction{1e-3};
  /// Quantisation steps (0: none), the reading rounded to a multiple: y = r round((C x + v) / r); the
  /// filter's measurement variance is noise^2 + r^2 / 12.
  double encoder_resolution{0.0}, strain_resolution{0.0}, tip_resolution{0.0};
  /// Whether simulate logs the measured signals (meas_theta1, meas_strain1, ...; on when the problem
  /// has a `sensors` key).
  bool log{false};
  bool ideal() const { return estimator == "ideal"; }
};

/// The measurement equation of a sensor set on a model.
struct SensorModel {
  Mat C;                           ///< p x 2nq
  Vec noise_std;                   ///< p
  Vec resolution;                  ///< p, quantisation steps (0: none)
  Vec offset;                      ///< p, C x_lin when measuring deviations from x_lin (else 0)
  std::vector<std::string> names;  ///< e.g. encoder1, strain2, tip1
  int size() const { return static_cast<int>(C.rows()); }
  /// The standard deviation the filter assumes per channel: sqrt(noise^2 + resolution^2 / 12).
  Vec effective_std() const;
  bool quantised() const { return resolution.size() > 0 && resolution.maxCoeff() > 0; }
};
/// @throws InputError when the set is empty, or a channel has neither noise nor a resolution (or one
///   is negative or not finite).
SensorModel make_sensor_model(const ArmModel& model, const SensorSpec& spec);

/// A reading of the sensors at state x (absolute, not a deviation): y = C x + v, each channel rounded
/// to its resolution; `normal` draws the standard normal noise, one per channel in order.
template <class Normal>
Vec measure(const SensorModel& s, const Eigen::Ref<const Vec>& x, Normal&& normal) {
  Vec y = s.C * x;
  for (Eigen::Index i = 0; i < y.size(); ++i) {
    y(i) += s.noise_std(i) * normal();
    if (s.resolution(i) > 0) y(i) = s.resolution(i) * std::round(y(i) / s.resolution(i)) + 0.0;  // no -0
  }
  return y;
}
/// The log column of each channel: meas_theta1, meas_strain2, meas_tip1, ...
std::vector<std::string> measurement_columns(const SensorModel& s);
/// Appends the measurement columns to a simulation log (state [q; qd] in columns 1 .. 2 nq), one reading
/// per row drawn from `seed` — for the logs of controllers that do not measure through these sensors.
void append_measurements(Table& log, const SensorModel& s, int nq, std::uint64_t seed);

/// PBH observability of (Ad, C) on the sampled model (states scaled by x_scale, outputs by their noise):
/// empty if every mode is observable, else the first unobservable one in words (frequency, the state it
/// lives in, the smallest PBH singular value).
std::string unobservable_mode(const ArmModel& model, const Mat& Ad, const SensorModel& sensors, const Vec& x_scale,
                              double T, double tol = 1e-8);

/// The name of state index i of x = [q; qdot]: theta1, delta2_1, dtheta2, ...
std::string state_name(const ArmModel& model, int i);

}  // namespace flexarm
