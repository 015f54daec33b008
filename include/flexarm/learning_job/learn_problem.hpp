#pragma once
/// @file Learning problems for `flexarm learn`: a YAML file, or the JSON format of ../shared/data/rl
/// (YAML is a superset of JSON, so one reader does both). Keys: A, B, Q, R, time_domain
/// (continuous | discrete, default continuous), discount (per-step gamma of a discrete problem, null = 1),
/// discount_rate (alpha [1/s] of a continuous one), initial_gain_K0, x0, sample_time, name, and the
/// section `learn:` (problems/README.md lists its keys). Descriptive keys of the data collection (id,
/// source, printed_output, computed_here, ...) are accepted and ignored; its `data.interval_T_s` and
/// `data.num_intervals_N` set the interval and the batch size unless `learn:` does.
#include <string>

#include "flexarm/learning/learn_job.hpp"

namespace flexarm {

/// @throws InputError naming the file, line and key of a missing or malformed entry.
LearnProblem load_learn_problem(const std::string& path);

/// The fully resolved problem (every default filled in) as YAML that load_learn_problem reads back.
std::string to_yaml(const LearnProblem& problem);

}  // namespace flexarm
