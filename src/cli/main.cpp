// flexarm command-line entry point (CLI11).
#include <iostream>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include "cli/commands.hpp"
#include "flexarm/io/atomic_output.hpp"
#include "flexarm/core/error.hpp"

namespace {
/// An error message is echoed whole up to this size (a value quoted from a hostile file can be huge).
constexpr std::size_t kMaxMessageBytes = 4000;
}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"flexarm: design and validation of two-link flexible manipulator control"};
  app.set_version_flag("--version", std::string("flexarm ") + FLEXARM_VERSION);
  app.require_subcommand(1);
  int exit_code = flexarm::cli::kExitOk;
  flexarm::cli::add_model_command(app, exit_code);
  flexarm::cli::add_simulate_command(app, exit_code, argv[0]);
  flexarm::cli::add_linearize_command(app, exit_code);
  flexarm::cli::add_riccati_command(app, exit_code);
  flexarm::cli::add_learn_command(app, exit_code);
  flexarm::cli::add_identify_command(app, exit_code);
  flexarm::cli::add_tune_command(app, exit_code);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // --help and --version exit 0; every command-line error is bad input: exit 2 like a bad file
    // (CLI11's own codes 101-114 are not documented anywhere a user looks).
    const int code = app.exit(e);
    return code == 0 ? 0 : flexarm::cli::kExitBadInput;
  } catch (const flexarm::ExistingOutputError& e) {
    std::cerr << "flexarm: error: --out " << flexarm::printable(e.path.string())
              << (e.not_a_folder ? ": exists and is not a folder; give a folder that does not exist\n"
                                 : ": exists and is not empty; give another folder, or --force to replace it "
                                   "(everything in it is deleted)\n");
    return flexarm::cli::kExitBadInput;
  } catch (const flexarm::InputError& e) {
    std::cerr << "flexarm: error: " << flexarm::printable(e.what(), kMaxMessageBytes, true) << "\n";
    return flexarm::cli::kExitBadInput;
  } catch (const std::exception& e) {
    std::cerr << "flexarm: internal error: " << flexarm::printable(e.what(), kMaxMessageBytes, true) << "\n";
    return 1;
  }
  return exit_code;
}
