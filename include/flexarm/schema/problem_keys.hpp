#pragma once
/// @file Numeric values of a problem addressed by key path, e.g. `plant.links[0].EI`,
/// `plant.payload.mass`, `controllers.ct_pid.kp[1]`, `plant.damping.modal_zeta` — the names of the
/// problem file (problems/README.md). Paths resolve in the fully resolved problem (to_yaml), so every
/// default is addressable; a changed problem is re-read and re-validated by load_problem_text, so an
/// invalid value is refused with the message a file with that value would get. The mechanism behind the
/// decision variables of a tuning job and the estimated parameters of a grey-box identification.
#include <string>
#include <utility>
#include <vector>

#include "flexarm/schema/problem.hpp"

namespace flexarm {

/// @throws InputError naming the key when it does not lead to a number.
double problem_value(const Problem& problem, const std::string& key);

/// One `KEY=VALUE` override (`--set`): KEY a key path as above, VALUE YAML text — a number, a word
/// (`dopri5`), a flow sequence (`[200, 200]`) or map — that replaces the value at KEY.
struct ProblemSetting {
  std::string key, value;
};

/// "KEY=VALUE" split at the first '='. @throws InputError naming the text when either side is empty.
ProblemSetting parse_problem_setting(const std::string& text);

/// The problem with these settings applied (in order), re-validated as a file with those values would
/// be. KEY must exist in the resolved problem (every default is there; a key under controller_model,
/// when the problem has none, starts from a copy of the plant); where it holds a number, VALUE must be a
/// finite number. @throws InputError naming the KEY=VALUE and the reason.
Problem with_problem_settings(const Problem& problem, const std::vector<ProblemSetting>& settings);

/// The problem with these values set (in order), re-validated.
/// @throws InputError naming the key (unknown, not a number) or the value (refused by the validation).
Problem with_problem_values(const Problem& problem, const std::vector<std::pair<std::string, double>>& values);

}  // namespace flexarm
