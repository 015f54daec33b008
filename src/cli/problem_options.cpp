#include "cli/problem_options.hpp"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <iostream>

#include <fmt/format.h>

#include "flexarm/core/error.hpp"
#include "flexarm/io/atomic_output.hpp"
#include "flexarm/schema/problem_keys.hpp"

namespace flexarm::cli {

void add_set_option(CLI::App* sub, std::vector<std::string>& sets, const std::string& what) {
  sub->add_option("--set", sets,
                  "KEY=VALUE: set a value of " + what +
                      " by key path (repeatable; e.g. plant.payload.mass=0.5, controllers.ct_pid.kp=[200,200]; "
                      "problems/README.md)")
      ->take_all()
      ->allow_extra_args(false);
}

void add_output_options(CLI::App* sub, const OutputFlags& f) {
  if (f.out) add_out_option(sub, *f.out, f.default_out.rfind("none", 0) == 0 ? "Write summary.json and versions.json here (" + f.default_out + ")" : "Run directory (default " + f.default_out + ")");
  if (f.force) sub->add_flag("--force", *f.force, "Replace --out if it exists and is not empty (its contents are deleted)");
  if (f.json) sub->add_flag("--json", *f.json, "Print the summary as one JSON object on stdout instead of the text");
  if (f.no_plots) sub->add_flag("--no-plots", *f.no_plots, "Do not draw " + f.figures);
}

CLI::Option* add_out_option(CLI::App* sub, std::string& out, const std::string& help, const std::string& name) {
  return sub->add_option(name, out, help)->transform(CLI::Validator(
      [](std::string& text) {
        try {
          text = output_path(text, "").string();
        } catch (const InputError& e) {
          return std::string(e.what());
        }
        return std::string();
      },
      ""))->type_name("DIR");
}

CLI::Validator name_list_item() {
  return CLI::Validator(
      [](std::string& item) {
        if (item.empty()) return std::string("an empty name in the list (two commas, or a comma at an end)");
        if (item.front() == '-') return "'" + item + "' is an option, not a name";
        return std::string();
      },
      "");
}

CLI::Validator decimal_integer(long long lo, long long hi) {
  return CLI::Validator(
      [lo, hi](std::string& text) {
        const std::string range = fmt::format("a decimal integer in [{}, {}]", lo, hi);
        const size_t digits = text.find_first_not_of("0123456789", text.empty() || text[0] != '-' ? 0 : 1);
        if (text.empty() || digits != std::string::npos || text == "-" || (text.size() > 1 && text[0] == '0'))
          return fmt::format("'{}' is not {}", text, range);
        errno = 0;
        const long long v = std::strtoll(text.c_str(), nullptr, 10);
        if (errno == ERANGE || v < lo || v > hi) return fmt::format("{} is out of range: give {}", text, range);
        return std::string();
      },
      "");
}

Problem load_problem_with(const std::string& path, const std::vector<std::string>& sets) {
  const Problem p = load_problem(path);
  std::vector<ProblemSetting> settings;
  for (const auto& s : sets) settings.push_back(parse_problem_setting(s));
  return with_problem_settings(p, settings);
}

Vec configuration_arg(const std::vector<double>& q, int nq, const char* flag) {
  try {
    return configuration_option(std::string(flag).substr(2), q, nq);
  } catch (const OptionError& e) {
    throw InputError(e.message_with("--"));
  }
}

void print_outcome(nlohmann::json j, const std::string& text, const std::filesystem::path& results, bool json,
                   bool no_plots) {
  if (json) {
    j["results"] = results.string();
    std::cout << j.dump(2) << "\n";
    return;
  }
  std::cout << text;
  if (!no_plots && j.contains("figures") && j["figures"].is_string())
    fmt::print("figures: {}\n", j["figures"].get<std::string>());
  fmt::print("results: {}\n", results.string());
}

}  // namespace flexarm::cli
