#pragma once
/// @file A linear plant x' = A x + B u (or x+ = A x + B u) as the learners' environment. The learners
/// never see A (and see B only where their method allows it): they query the plant for data.
///
/// Continuous time: one query is an interval [t, t + T] under the behaviour u(t) = -K x(t) + e(t), where
/// e is the exploration signal at absolute time t. The answer holds, with the discount weight
/// w(s) = exp(-alpha (s - t)) of the cost (x~ = sqrt(w) x, u~ = sqrt(w) u),
///   x(t), x~(t + T), Ixx = int x~ x~^T ds, Ixu = int x~ u~^T ds.
/// A discounted problem is then the undiscounted one for A - alpha/2 I in the weighted data, so the
/// learners need no discount-specific code. The integrals are exact (Van Loan's block exponential on
/// each hold sub-step) when e is piecewise constant; a multi-sine e (Jiang & Jiang's exploration) is
/// integrated with CVODE (Adams, rtol 1e-12) together with the integrals.
#include <cstdint>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "flexarm/core/types.hpp"

namespace flexarm {

/// The exploration (probing) signal e(t) added to the behaviour policy.
struct Exploration {
  enum class Kind {
    kNone,       ///< e = 0 (excitation only from resets of the state)
    kGaussian,   ///< piecewise constant, i.i.d. N(0, amplitude^2) per hold sub-step (exact data)
    kMultiSine,  ///< e_j(t) = amplitude * sum_i sin(w_ji t), w_ji uniform in [-max_frequency, max_frequency]
  };
  Kind kind{Kind::kGaussian};
  double amplitude{1.0};
  int sines{100};               ///< per input (multi-sine)
  double max_frequency{50.0};   ///< [rad/s] (multi-sine)
  int substeps{1};              ///< hold sub-steps per interval (Gaussian, continuous time)
};
const char* to_string(Exploration::Kind k);

/// One interval of continuous-time data (weighted by the discount, see the file comment).
struct IntervalData {
  Vec x0, x1;         ///< x(t) and x~(t + T)
  Mat Ixx;            ///< n x n
  Mat Ixu;            ///< n x m
  Vec x_end;          ///< x(t + T) unweighted (where the next interval starts)
  std::string error;  ///< non-empty if the integrator failed (then the rest is undefined)
  bool ok() const { return error.empty(); }
};

/// The plant. Immutable description (A, B, domain, the discount rate used to weight the data) plus the
/// mutable exploration generator (seeded) and the time of the next query.
class LinearPlant {
 public:
  /// discount_rate: alpha [1/s] of a continuous-time cost (0 for none).
  LinearPlant(bool continuous, Mat A, Mat B, double discount_rate, Exploration exploration, std::uint64_t seed);
  ~LinearPlant();
  LinearPlant(const LinearPlant&) = delete;
  LinearPlant& operator=(const LinearPlant&) = delete;

  int n() const { return static_cast<int>(A_.rows()); }
  int m() const { return static_cast<int>(B_.cols()); }
  bool continuous() const { return continuous_; }

  /// Discrete time: the period the exploration signal's time advances by per sample (default 1).
  void set_sample_time(double dt) { dt_ = dt; }
  /// Discrete time: x+ = A x + B u.
  Vec step(const Vec& x, const Vec& u) const;
  /// Discrete time: the exploration e_k of the next sample (advances the generator).
  Vec next_exploration();

  /// Continuous time: the interval [t, t + T] from x under u = -K x + e (t advances by T).
  IntervalData interval(const Vec& x, const Mat& K, double T);
  /// Continuous time: as interval(), with e = 0 regardless of the exploration.
  IntervalData interval_without_exploration(const Vec& x, const Mat& K, double T);

  /// A random initial state with i.i.d. N(0, scale^2) entries (for resets), from the plant's generator.
  Vec random_state(double scale);

  double time() const { return t_; }

 private:
  IntervalData exact_interval(const Vec& x, const Mat& K, double T, bool explore);
  IntervalData integrated_interval(const Vec& x, const Mat& K, double T);

  bool continuous_;
  Mat A_, B_;
  double alpha_;
  Exploration exploration_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  Mat frequencies_;  ///< m x sines (multi-sine)
  double t_{0.0};
  double dt_{1.0};
};


}  // namespace flexarm
