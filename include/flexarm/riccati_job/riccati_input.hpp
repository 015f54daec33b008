#pragma once
/// @file Riccati inputs: the JSON format of the CAREX/DAREX collection (../shared/data/riccati, keys A,
/// B, Q, R, optional S, `collection` starting with CAREX/DAREX or `kind`, optional X_known) and of the
/// learning cases (../shared/data/rl: `time_domain`, `discount`), or a YAML file with the same keys.
#include <optional>
#include <string>

#include "flexarm/riccati/riccati.hpp"

namespace flexarm {

struct RiccatiInput {
  std::string name;
  RiccatiProblem problem;
  std::optional<Mat> X_known;
  Mat K0;  ///< initial_gain_K0 if given
  std::string note;  ///< where Q and R came from, when not from the file itself (--plant)
};

/// @throws InputError naming the file and the key of a missing or malformed entry.
RiccatiInput load_riccati_input(const std::string& path);

}  // namespace flexarm
