#include "flexarm/model/payload_schedule.hpp"

#include <algorithm>
#include <limits>

#include "flexarm/core/error.hpp"

namespace flexarm {

PayloadSchedule::PayloadSchedule(PayloadParams nominal, std::vector<PayloadStep> steps)
    : nominal_(nominal), steps_(std::move(steps)) {
  FLEXARM_CHECK(std::is_sorted(steps_.begin(), steps_.end(),
                               [](const PayloadStep& a, const PayloadStep& b) { return a.t < b.t; }),
                "payload steps must be sorted by time");
}

const PayloadParams& PayloadSchedule::at(double t) const {
  const PayloadParams* p = &nominal_;
  for (const auto& s : steps_) {
    if (s.t <= t) p = &s.payload;
  }
  return *p;
}

double PayloadSchedule::next_change_after(double t) const {
  for (const auto& s : steps_) {
    if (s.t > t) return s.t;
  }
  return std::numeric_limits<double>::infinity();
}

}  // namespace flexarm
