#pragma once
/// @file Figures of a run with gnuplot: per controller the paper's Fig. 5-7 set (a)-(h), the payload
/// (Fig. 8), the adaptive estimate and the RL gains, and one overlay figure per quantity comparing the
/// controllers. The scripts stay beside the PNGs (plots/*.gp), with the drawing tables they read
/// (plots/<controller>.dat).
#include <string>
#include <vector>

#include "flexarm/io/atomic_output.hpp"
#include "flexarm/schema/run_output.hpp"

namespace flexarm {

/// Writes plots/ into the staged run directory. Returns an empty string on success, else why the
/// figures are missing (gnuplot absent or failed); the run itself is not affected.
std::string make_plots(const StagedDirectory& dir, const std::vector<ControllerRun>& runs);

}  // namespace flexarm
