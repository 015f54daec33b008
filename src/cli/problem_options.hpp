#pragma once
// The options every subcommand that reads a problem shares: --set KEY=VALUE (io/problem_keys.hpp) and
// --q, the configuration (model: where B, h are evaluated; simulate: the initial q; riccati --plant and
// linearize: the linearisation point).
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "flexarm/core/types.hpp"
#include "flexarm/io/problem.hpp"

namespace flexarm::cli {

/// Registers --set (repeatable) on the subcommand; `what` names the problem it changes.
void add_set_option(CLI::App* sub, std::vector<std::string>& sets, const std::string& what = "the problem");

/// The problem file read and the --set values applied in order, re-validated.
Problem load_problem_with(const std::string& path, const std::vector<std::string>& sets);

/// --q as an nq-vector (zero when not given). @throws InputError naming the flag when the count or a
/// value is wrong.
Vec configuration_arg(const std::vector<double>& q, int nq, const char* flag = "--q");

}  // namespace flexarm::cli
