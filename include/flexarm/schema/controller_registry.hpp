#pragma once
/// @file The controllers a problem can define, in one table. Each kind has its name (the key under
/// `controllers:` and in `run.controllers`), a one-line summary, whether `tune` may search its gains,
/// the reader and writer of its spec, its factory, and what a run writes for it besides the log. The
/// problem reader and writer, make_controller, the tuning job, the CLI help and the run outputs all go
/// through the table. Adding a controller: its control/ files, its spec struct in schema/problem.hpp, its
/// src/schema/controllers/<name>.cpp, and one line in src/schema/controller_registry.cpp.
#include <memory>
#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "flexarm/simulation/controller.hpp"
#include "flexarm/schema/problem.hpp"
#include "flexarm/io/yaml_reader.hpp"
#include "flexarm/model/arm_model.hpp"

namespace flexarm {

struct ControllerRun;  // schema/run_output.hpp

struct ControllerKind {
  const char* name;
  const char* summary;
  bool tunable;  ///< fixed gains that `tune` can search (rl_modal learns its own)
  /// Reads and validates controllers.<name> into problem.controllers (InputError at the key).
  void (*read)(const io::YamlReader& spec, Problem& problem);
  /// The resolved spec, as read() reads it back.
  YAML::Node (*write)(const Problem& problem);
  /// The controller (model-dependent checks included: InputError naming the key).
  std::unique_ptr<Controller> (*make)(const Problem& problem, const ArmModel& model);
  /// Fills what a run writes for it besides the log (updates, final gain, design); null when nothing.
  void (*collect)(const Controller& controller, ControllerRun& run);
  /// Simulation cost relative to a fixed-gain controller on the same run (measured, bench_simulation):
  /// the main job hands the costliest out first so that two workers finish together.
  double relative_cost{1.0};
};

/// Every kind, in the canonical order (a problem without `run:` runs its controllers in this order).
const std::vector<ControllerKind>& controller_kinds();
/// The kind called `name`, or null.
const ControllerKind* find_controller_kind(const std::string& name);
/// The names joined by `separator` ("ct_pid, adaptive, ..."), only the tunable ones if asked.
std::string controller_kind_names(const std::string& separator, bool tunable_only = false);

}  // namespace flexarm
