#pragma once
// One function per subcommand; each registers its options and a callback on the app.
#include <CLI/CLI.hpp>

namespace flexarm::cli {

/// Exit codes: 0 ok, 2 bad input (nothing written), 3 the computation ran but its status is not ok
/// (results written, with the status inside).
inline constexpr int kExitOk = 0;
inline constexpr int kExitBadInput = 2;
inline constexpr int kExitNotOk = 3;

void add_model_command(CLI::App& app, int& exit_code);
void add_simulate_command(CLI::App& app, int& exit_code, const std::string& argv0);
void add_riccati_command(CLI::App& app, int& exit_code);
void add_learn_command(CLI::App& app, int& exit_code);
void add_identify_command(CLI::App& app, int& exit_code);
void add_tune_command(CLI::App& app, int& exit_code);
void add_linearize_command(CLI::App& app, int& exit_code);
void add_frf_command(CLI::App& app, int& exit_code);

}  // namespace flexarm::cli
