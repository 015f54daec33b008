#pragma once
/// @file Figures with gnuplot (Debian's gnuplot-nox, pngcairo): a script's header, the drawing table of
/// a long log, running a script in a folder, and the check that every figure it names is complete.
#include <filesystem>
#include <string>
#include <vector>

#include "flexarm/core/table.hpp"

namespace flexarm {

/// The start of a figure script: reset, the PNG terminal of w x h pixels writing `png` (a path relative
/// to gnuplot's working folder), comma-separated data with column headers, a grid and the key.
std::string gnuplot_header(const std::string& png, int w, int h);

/// The columns of `log` that a figure draws (t first), with at most `max_rows` rows: every row when the
/// log is that short, else a min–max decimation (per bucket of consecutive rows, each column's minimum
/// at the bucket's first time and its maximum at its last), which draws the same envelope.
Table drawing_table(const Table& log, const std::vector<std::string>& columns, size_t max_rows);

/// The figures a script draws: every `set output '<path>'` (a script_string literal), relative to `dir`
/// (gnuplot's working folder).
std::vector<std::filesystem::path> script_outputs(const std::string& script, const std::filesystem::path& dir);

/// Every figure drawn and complete (a PNG ending in its IEND chunk), or OutputError naming those that
/// are not, with the last lines of gnuplot's `log`: a result folder never holds a half-written figure.
void require_figures(const std::vector<std::filesystem::path>& pngs, const std::filesystem::path& log);

/// Writes `script` to `<dir>/<name>.gp` and runs gnuplot on it in `dir` (log in `<dir>/gnuplot.log`), so
/// the script names its files relative to `dir`, each text through script_string (script_string.hpp).
/// Returns an empty string on success, else why there is no figure (gnuplot absent or failed).
std::string run_gnuplot(const std::filesystem::path& dir, const std::string& name, const std::string& script);

}  // namespace flexarm
