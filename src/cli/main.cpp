// flexarm command-line entry point (CLI11).
#include <algorithm>
#include <iostream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include "cli/commands.hpp"
#include "flexarm/io/atomic_output.hpp"
#include "flexarm/core/error.hpp"

namespace {
/// An error message is echoed whole up to this size (a value quoted from a hostile file can be huge).
constexpr std::size_t kMaxMessageBytes = 4000;

/// Edit distance (insertions, deletions, substitutions, adjacent transpositions) of two short words.
size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::vector<size_t>> d(a.size() + 1, std::vector<size_t>(b.size() + 1));
  for (size_t i = 0; i <= a.size(); ++i) d[i][0] = i;
  for (size_t j = 0; j <= b.size(); ++j) d[0][j] = j;
  for (size_t i = 1; i <= a.size(); ++i)
    for (size_t j = 1; j <= b.size(); ++j) {
      d[i][j] = std::min({d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1)});
      if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1]) d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
    }
  return d[a.size()][b.size()];
}

/// The known word nearest `word` when it is a likely misspelling (at most 2 edits, and fewer than a
/// third of its letters), else empty.
std::string nearest(const std::string& word, const std::vector<std::string>& known) {
  std::string best;
  size_t best_d = 3;
  for (const auto& k : known) {
    const size_t d = edit_distance(word, k);
    if (d < best_d && 3 * d < std::max<size_t>(word.size(), 3)) best = k, best_d = d;
  }
  return best;
}

/// "did you mean ...?" for a mistyped subcommand or option of the command line, or empty.
std::string suggestion(CLI::App& app, int argc, char** argv) {
  if (argc < 2) return {};
  std::vector<std::string> commands;
  for (const CLI::App* sub : app.get_subcommands([](CLI::App*) { return true; })) commands.push_back(sub->get_name());
  const std::string first = argv[1];
  CLI::App* sub = nullptr;
  try {
    sub = app.get_subcommand(first);
  } catch (const CLI::OptionNotFound&) {
    const std::string near = first.rfind("-", 0) == 0 ? std::string() : nearest(first, commands);
    return near.empty() ? std::string() : fmt::format("did you mean '{}'? (not a command: '{}')", near,
                                                      flexarm::printable(first));
  }
  std::vector<std::string> flags;
  for (const CLI::Option* o : sub->get_options())
    for (const auto& n : o->get_lnames()) flags.push_back("--" + n);
  for (int i = 2; i < argc; ++i) {
    std::string arg = argv[i];
    if (arg.rfind("--", 0) != 0) continue;
    arg = arg.substr(0, arg.find('='));
    if (std::find(flags.begin(), flags.end(), arg) != flags.end()) continue;
    const std::string near = nearest(arg, flags);
    if (!near.empty()) return fmt::format("did you mean {}? (flexarm {} has no option {})", near, first, flexarm::printable(arg));
  }
  return {};
}
}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"flexarm: design and validation of two-link flexible manipulator control"};
  app.set_version_flag("--version", std::string("flexarm ") + FLEXARM_VERSION);
  app.require_subcommand(1);
  int exit_code = flexarm::cli::kExitOk;
  flexarm::cli::add_model_command(app, exit_code);
  flexarm::cli::add_simulate_command(app, exit_code, argv[0]);
  flexarm::cli::add_linearize_command(app, exit_code);
  flexarm::cli::add_frf_command(app, exit_code);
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
    if (code != 0)
      if (const std::string hint = suggestion(app, argc, argv); !hint.empty()) std::cerr << "flexarm: " << hint << "\n";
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
