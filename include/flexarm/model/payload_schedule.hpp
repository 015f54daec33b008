#pragma once
/// @file Piecewise-constant tip payload over time (pick-up / release steps).
#include <vector>

#include "flexarm/model/arm_params.hpp"

namespace flexarm {

/// From time t on, the tip body is `payload` (until the next step).
struct PayloadStep {
  double t{0.0};          ///< [s]
  PayloadParams payload;  ///< mass [kg] and inertia about the tip [kg m^2]
};

/// Sorted steps; before the first step (or with none) the nominal payload applies.
class PayloadSchedule {
 public:
  PayloadSchedule() = default;
  PayloadSchedule(PayloadParams nominal, std::vector<PayloadStep> steps);
  const PayloadParams& at(double t) const;
  /// The first step time strictly after t, or +inf.
  double next_change_after(double t) const;
  const std::vector<PayloadStep>& steps() const { return steps_; }

 private:
  PayloadParams nominal_;
  std::vector<PayloadStep> steps_;
};

}  // namespace flexarm
