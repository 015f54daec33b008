#pragma once
/// @file JSON helpers shared by the outputs (summaries, --json).
#include <cmath>
#include <vector>

#include <nlohmann/json.hpp>

#include "flexarm/core/status.hpp"
#include "flexarm/core/types.hpp"

namespace flexarm {

/// A number, or null when it is not finite (JSON has no NaN or infinity).
inline nlohmann::json json_number(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

/// A matrix as an array of rows.
inline nlohmann::json json_rows(const Mat& m) {
  nlohmann::json j = nlohmann::json::array();
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    std::vector<double> r(static_cast<size_t>(m.cols()));
    for (Eigen::Index k = 0; k < m.cols(); ++k) r[static_cast<size_t>(k)] = m(i, k);
    j.push_back(r);
  }
  return j;
}

/// Writes a status as its two keys: "status" (the code) and "message" (empty when ok).
inline void put_status(nlohmann::json& j, const Status& s) {
  j["status"] = s.code;
  j["message"] = s.message;
}

}  // namespace flexarm
