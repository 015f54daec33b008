#pragma once
// The options every subcommand that reads a problem shares: --set KEY=VALUE (schema/problem_keys.hpp) and
// --q, the configuration (model: where B, h are evaluated; simulate: the initial q; riccati --plant and
// linearize: the linearisation point).
#include <filesystem>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "flexarm/core/types.hpp"
#include "flexarm/schema/problem.hpp"

namespace flexarm::cli {

/// Registers --set (repeatable) on the subcommand; `what` names the problem it changes.
void add_set_option(CLI::App* sub, std::vector<std::string>& sets, const std::string& what = "the problem");

/// Registers an output-folder option (`--out`, or `name`): a given path is made the one spelling of
/// io/atomic_output's output_path (so DIR/ is DIR); an empty one, or ".", "..", is a command-line error
/// (exit 2), never the default folder.
CLI::Option* add_out_option(CLI::App* sub, std::string& out, const std::string& help, const std::string& name = "--out");

/// The output options a command shares, each registered when its pointer is set: --out DIR (through
/// add_out_option; `default_out` names the default folder), --force (replace a non-empty --out),
/// --json (the summary on stdout instead of the text), --no-plots (skip `figures`).
struct OutputFlags {
  std::string* out{nullptr};
  bool* force{nullptr};
  bool* json{nullptr};
  bool* no_plots{nullptr};
  std::string default_out{"results/<name>-<UTC time>-<pid>"};
  std::string figures{"the figures"};
};
void add_output_options(CLI::App* sub, const OutputFlags& flags);

/// A job's outcome on stdout: with --json its summary with "results" (the folder), else its text, why a
/// figure is missing (a summary whose "figures" is a string) and the folder.
void print_outcome(nlohmann::json summary, const std::string& text, const std::filesystem::path& results, bool json,
                   bool no_plots);

/// A validator for the items of a comma-separated list of names (--estimate, --inputs, --outputs, ...):
/// each non-empty and not an option (`--estimate ,` or `--estimate --json` is an error, not a name).
CLI::Validator name_list_item();

/// A validator for an integer option: decimal digits only (CLI11 reads 0x10 as 16 and 010 as 8) and in
/// [lo, hi] (a value beyond the type is refused, never clamped).
CLI::Validator decimal_integer(long long lo, long long hi);

/// The problem file read and the --set values applied in order, re-validated.
Problem load_problem_with(const std::string& path, const std::vector<std::string>& sets);

/// --q as an nq-vector (zero when not given). @throws InputError naming the flag when the count or a
/// value is wrong.
Vec configuration_arg(const std::vector<double>& q, int nq, const char* flag = "--q");

}  // namespace flexarm::cli
