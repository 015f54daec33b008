#pragma once
/// @file CSV tables: a table out, named columns, whitespace tables and torque profiles in.
#include <string>
#include <vector>

#include "flexarm/core/table.hpp"
#include "flexarm/core/types.hpp"

namespace flexarm {

/// The table as CSV text (header row, then one row per table row, %.10g).
std::string to_csv(const Table& log);

/// Reads the named columns (any order in the file, extra columns ignored) of a CSV with a header row
/// into a rows x names matrix; blank lines are skipped.
/// @throws InputError naming the file, row and column of a missing or bad cell.
Mat read_csv_columns(const std::string& path, const std::vector<std::string>& names);

/// The header row of a CSV file (trimmed cell names).
/// @throws InputError for a missing or empty file.
std::vector<std::string> read_csv_header(const std::string& path);

/// The sample time of a time column: strictly increasing, uniform to 1e-6 relative (a time step that
/// differs — a gap, jitter, a repeated or decreasing stamp — is reported with its row, counted like the
/// file's rows with the header as row 1).
/// @throws InputError naming the file, row and the two steps.
double uniform_sample_time(const std::string& path, const Vec& t);

/// Reads a whitespace-separated numeric table without a header (tabs or spaces, CRLF or LF line ends,
/// blank lines skipped) whose columns are named by `names` (one name per column, all columns required);
/// returns the rows x names matrix.
/// @throws InputError naming the file, row and column of a short row or a bad / non-finite cell.
Mat read_whitespace_columns(const std::string& path, const std::vector<std::string>& names);

/// Reads a torque profile: header with columns t, tau1, tau2 (any order, extra columns ignored),
/// strictly increasing t, finite values: the rows of an open-loop TorqueProfile
/// (simulation/controller.hpp).
/// @throws InputError naming the file, row and column of a bad cell.
struct TorqueRows {
  std::vector<double> times;
  std::vector<Vec2> torques;
};
TorqueRows read_torque_profile(const std::string& path);

}  // namespace flexarm
