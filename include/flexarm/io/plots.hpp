#pragma once
/// @file Figures of a run with gnuplot (Debian's gnuplot-nox, pngcairo): per controller the paper's
/// Fig. 5-7 set (a)-(h), the payload (Fig. 8), the adaptive estimate and the RL gains, and one overlay
/// figure per quantity comparing the controllers. The scripts stay beside the PNGs (plots/*.gp), with
/// the drawing tables they read (plots/<controller>.dat).
#include <filesystem>
#include <string>
#include <vector>

#include "flexarm/io/atomic_output.hpp"
#include "flexarm/io/run_output.hpp"

namespace flexarm {

/// The columns of `log` that a figure draws (t first), with at most `max_rows` rows: every row when the
/// log is that short, else a min–max decimation (per bucket of consecutive rows, each column's minimum
/// at the bucket's first time and its maximum at its last), which draws the same envelope.
Table drawing_table(const Table& log, const std::vector<std::string>& columns, size_t max_rows);

/// Writes plots/ into the staged run directory. Returns an empty string on success, else why the
/// figures are missing (gnuplot absent or failed); the run itself is not affected.
std::string make_plots(const StagedDirectory& dir, const std::vector<ControllerRun>& runs);

/// Writes `script` to `<dir>/<name>.gp` and runs gnuplot on it in `dir` (log in `<dir>/gnuplot.log`), so
/// the script names its files relative to `dir`, each text through script_string (script_string.hpp).
/// Returns an empty string on success, else why there is no figure (gnuplot absent or failed).
std::string run_gnuplot(const std::filesystem::path& dir, const std::string& name, const std::string& script);

}  // namespace flexarm
