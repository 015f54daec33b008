#pragma once
/// @file The outcome of an identification run (modal or grey-box): the enum the summary's "status" is
/// written from, with the message saying why when it is not ok.
#include <string>

namespace flexarm {

enum class IdentifyStatus {
  kOk,                ///< converged, with a covariance, validated
  kNotConverged,      ///< Ceres stopped before convergence (the message is its own)
  kValidationFailed,  ///< the identified model could not be simulated on the held-out part
  kNoCovariance,      ///< a parameter the data cannot see: no uncertainty (the message names it)
};
const char* to_string(IdentifyStatus s);  ///< ok | not_converged | validation_failed | no_covariance

}  // namespace flexarm
