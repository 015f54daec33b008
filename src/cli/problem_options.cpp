#include "cli/problem_options.hpp"

#include <cmath>

#include <fmt/format.h>

#include "flexarm/core/error.hpp"
#include "flexarm/io/problem_keys.hpp"

namespace flexarm::cli {

void add_set_option(CLI::App* sub, std::vector<std::string>& sets, const std::string& what) {
  sub->add_option("--set", sets,
                  "KEY=VALUE: set a value of " + what +
                      " by key path (repeatable; e.g. plant.payload.mass=0.5, controllers.ct_pid.kp=[200,200]; "
                      "problems/README.md)")
      ->take_all()
      ->allow_extra_args(false);
}

Problem load_problem_with(const std::string& path, const std::vector<std::string>& sets) {
  const Problem p = load_problem(path);
  std::vector<ProblemSetting> settings;
  for (const auto& s : sets) settings.push_back(parse_problem_setting(s));
  return with_problem_settings(p, settings);
}

Vec configuration_arg(const std::vector<double>& q, int nq, const char* flag) {
  if (q.empty()) return Vec::Zero(nq);
  if (static_cast<int>(q.size()) != nq)
    throw InputError(fmt::format("{} has {} values, the model has nq = {} (joint angles, then link deflections)", flag,
                                 q.size(), nq));
  for (size_t i = 0; i < q.size(); ++i)
    if (!std::isfinite(q[i])) throw InputError(fmt::format("{}: value {} is {}; give finite numbers", flag, i + 1, q[i]));
  return Eigen::Map<const Vec>(q.data(), nq);
}

}  // namespace flexarm::cli
