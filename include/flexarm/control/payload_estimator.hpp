#pragma once
/// @file The tip payload from the sensors: a prediction-error (maximum-likelihood) estimate over a
/// sliding window, with its Cramér–Rao bound (docs/LEARNING.md, "The payload learner").
///
/// The payload is one number, the tip mass m (its inertia scaled with it). For a candidate m, the
/// sampled linearisation (Ad(m), Bd(m)) at the design's expansion point and the steady-state Kalman
/// filter the running estimator would use on it (gain L(m), innovation covariance S(m)) predict the
/// window's measurements:
///   e_k(m) = y_k - C x^_k|k-1,   x^_k+1|k = Ad x^_k|k-1 + Ad L e_k + Bd u_k,
/// started at the running filter's prior at the window's first sample; the first `burn` samples (the
/// start's transient) are not scored. The estimate minimises V(m) = 1/2 sum e_k^T S0^-1 e_k (S0 = S at
/// the current iterate) by Gauss–Newton in m, the sensitivity de/dm by a forward difference. At the
/// true m the innovations are white with covariance S, so I = sum (de/dm)^T S^-1 (de/dm) is the Fisher
/// information of m in the window and sigma = I^-1/2 the Cramér–Rao bound of any unbiased estimate
/// from it; chi2 = mean e^T S^-1 e / p (1 when model and noise levels are right) says how far to trust it.
#include <algorithm>
#include <cmath>
#include <map>
#include <string>

#include "flexarm/control/arm_lqr.hpp"
#include "flexarm/control/state_estimator.hpp"
#include "flexarm/model/arm_model.hpp"

namespace flexarm {

struct PayloadEstimatorOptions {
  double mass_min{0.0};   ///< [kg] the range searched
  double mass_max{2.0};
  long window{2000};      ///< samples per estimate
  long burn{100};         ///< samples of the start's transient not scored
  int max_iterations{8};  ///< Gauss–Newton iterations per estimate
  double step{1e-4};      ///< [kg] the forward difference of de/dm
  int lags{300};          ///< Newey–West lags of sigma_data (at most a quarter of the scored samples)
};

enum class PayloadEstimateStatus { kOk, kNotConverged, kAtBound, kModelFailed, kTooFewSamples };
const char* to_string(PayloadEstimateStatus s);

struct PayloadEstimate {
  PayloadEstimateStatus status{PayloadEstimateStatus::kTooFewSamples};
  std::string message;
  double mass{NAN};   ///< [kg]
  double sigma{NAN};  ///< [kg] the Cramér–Rao bound at the estimate (Gauss–Newton information^-1/2)
  /// [kg] the standard error from the data: the sandwich I^-1 V I^-1 with V the Newey–West estimate
  /// (`lags` Bartlett lags) of the variance of the score sum s_k = (de_k/dm)^T S^-1 e_k. Equal to sigma
  /// when the noise model is right; smaller when the data are less noisy than the filter assumes.
  double sigma_data{NAN};
  double chi2{NAN};   ///< mean e^T S^-1 e / p at the estimate
  int iterations{0};
  long samples{0};    ///< scored
  bool ok() const { return status == PayloadEstimateStatus::kOk; }
};

class PayloadEstimator {
 public:
  /// @param design the expansion point, weights and period the models are sampled at (hold-integrated
  ///   or not as the design); @param filter the running (non-ideal) estimator whose sensors and noise
  ///   covariances define the predictors. Both must outlive this object.
  PayloadEstimator(const ArmModel& model, const ArmLqr& design, const StateEstimator& filter,
                   PayloadEstimatorOptions options);
  void clear();
  /// One control sample: the measurement, the running filter's prior at it, the torque applied after it.
  void add(const Vec& y, const Vec& prior, const Vec2& u);
  bool full() const { return count_ >= opt_.window; }
  /// Enough samples for a first estimate (an eighth of the window, at least 2 burn-ins): the
  /// window grows from the start until full.
  bool ready() const { return count_ >= std::max(opt_.window / 8, 2 * opt_.burn); }
  /// Gauss–Newton from m0 on the last window.
  PayloadEstimate estimate(double m0);
  /// The sampled linearisation at payload mass m (the design's point, weights and period; no gain).
  const ArmLqr& model_at(double m);
  PayloadParams payload(double m) const;
  const PayloadEstimatorOptions& options() const { return opt_; }

 private:
  struct Predictor {
    ArmLqr sampled;
    Mat F, G, Sinv;  ///< x^_k+1|k = F x^_k|k-1 + G y_k + Bd u_k, F = Ad (I - L C), G = Ad L
    bool ok{false};
    std::string why;
  };
  const Predictor& predictor(double m);
  /// Innovations of the window (p x scored) under predictor c.
  void replay(const Predictor& c, Mat& E) const;
  /// Newey–West variance of sum_k s_k, s_k the column sums of SD .* E.
  double score_variance(const Mat& SD, const Mat& E) const;

  const ArmModel& model_;
  const ArmLqr& design_;
  const StateEstimator& filter_;
  PayloadEstimatorOptions opt_;
  Mat C_;
  Mat Y_, X0_, U_;  ///< ring buffers, one column per sample
  long head_{0}, count_{0};
  std::map<double, Predictor> cache_;
};

/// What the payload learner believes between the window estimates: a change beyond `threshold` sigma of
/// the belief restarts it at the new estimate; for one window after a change (the window still holds
/// data from before it) the belief follows the latest estimate; then the estimates of non-overlapping
/// windows (one per window length) are averaged by their information, so that at a constant payload
/// the belief keeps tightening as 1/sqrt(time) instead of stopping at one window's bound.
struct PayloadBelief {
  double mass{NAN}, sigma{NAN};
  bool changed{false};  ///< this estimate restarted the belief
};

class PayloadTracker {
 public:
  PayloadTracker(double window_s, double threshold) : window_(window_s), threshold_(threshold) {}
  void reset() { *this = PayloadTracker(window_, threshold_); }
  PayloadBelief update(double t, double mass, double sigma);
  PayloadBelief belief() const { return {mass_, info_ > 0 ? 1.0 / std::sqrt(info_) : NAN, false}; }

 private:
  double window_, threshold_;
  double mass_{NAN}, info_{0.0}, t_change_{0.0}, t_last_{0.0};
  bool averaging_{false};
};

}  // namespace flexarm
