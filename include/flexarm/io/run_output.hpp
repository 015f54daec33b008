#pragma once
/// @file What a simulation run writes: log.csv, summary.json, problem.resolved.yaml, versions.json.
#include <string>

#include "flexarm/io/atomic_output.hpp"
#include "flexarm/io/problem.hpp"
#include "flexarm/simulation/simulator.hpp"

namespace flexarm {

/// The summary of one run as a JSON text: status, message, integrator statistics, wall time and
/// metrics over the log (RMS/max joint error, tip deflection, torque).
std::string summary_json(const Problem& problem, const SimulationResult& result, const std::string& controller);

/// Writes the four files of a run into `dir` (not yet committed).
void write_run_files(const StagedDirectory& dir, const Problem& problem, const SimulationResult& result,
                     const std::string& controller);

/// versions.json text.
std::string versions_json();

}  // namespace flexarm
