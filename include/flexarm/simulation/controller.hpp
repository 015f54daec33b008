#pragma once
/// @file The controller interface: (t, state, reference) -> joint torques, evaluated at every control
/// sample and held (zero-order hold) until the next one; and the open-loop torque profile.
#include <optional>
#include <string>
#include <vector>

#include "flexarm/simulation/trajectory.hpp"
#include "flexarm/core/types.hpp"

namespace flexarm {

/// A controller's linear dynamics about its expansion point, when it has a state of its own (an
/// observer): from the readings y = measurement · x of its sensors (deviations from the expansion point),
///   ξ[k+1] = A ξ[k] + B y[k],   u[k] − τ0 = C ξ[k] + D y[k].
struct LinearCompensator {
  Mat A, B, C, D;
  Mat measurement;                 ///< p × 2nq
  std::vector<std::string> names;  ///< of the p readings
};

class Controller {
 public:
  virtual ~Controller() = default;
  /// Called once before a run.
  virtual void reset() {}
  /// Joint torques [N m] at sample time t for state x = [q; qd] (dim 2 nq). `dt` is the control period.
  virtual Vec2 torque(double t, const Eigen::Ref<const Vec>& x, const JointReference& ref, double dt) = 0;
  /// Names of internal signals logged beside the state (gains, estimates); empty by default.
  virtual std::vector<std::string> internal_names() const { return {}; }
  /// Current values of those signals.
  virtual void internals(std::vector<double>& out) const { out.clear(); }
  virtual std::string name() const = 0;
  /// Its linear dynamics when the torque is not a static map of the state (simulation/sampled_loop.hpp
  /// linearises static maps by differences); none by default.
  virtual std::optional<LinearCompensator> linear_compensator() const { return std::nullopt; }
};

/// Open loop: piecewise-constant torque from each row's time on (a CSV profile t, tau1, tau2).
class TorqueProfile final : public Controller {
 public:
  /// Rows must be sorted by strictly increasing time; before the first row the torque is zero.
  TorqueProfile(std::vector<double> times, std::vector<Vec2> torques);
  Vec2 torque(double t, const Eigen::Ref<const Vec>& x, const JointReference& ref, double dt) override;
  std::string name() const override { return "open_loop"; }
  /// Times at which the torque changes (the simulator treats them as discontinuities).
  const std::vector<double>& times() const { return times_; }

 private:
  std::vector<double> times_;
  std::vector<Vec2> torques_;
};

}  // namespace flexarm
