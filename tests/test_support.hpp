#pragma once
// What every flexarm test shares: where ../shared/data is, scratch folders of this process only, and a
// matrix comparison that prints both matrices and their difference when it fails.
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <sstream>
#include <string>

#include <Eigen/Core>
#include <gtest/gtest.h>

namespace flexarm::testing {

/// FLEXARM_SHARED_DATA, else the CMake cache variable's value.
inline std::filesystem::path shared_data() {
  if (const char* env = std::getenv("FLEXARM_SHARED_DATA")) return env;
  return FLEXARM_SHARED_DATA_DEFAULT;
}

/// True when the environment names the shared data folder: then data that are missing are a failure,
/// not a skip (.ci/run sets it when ../shared/data exists).
inline bool shared_data_required() { return std::getenv("FLEXARM_SHARED_DATA") != nullptr; }

/// A path for one test's files, unique to this process (a release and a sanitizer run, or two ctest
/// jobs, never share one) and not existing yet (the CLI's --out must not). Under
/// $TMPDIR/flexarm-tests-<pid>/, removed at exit unless FLEXARM_KEEP_SCRATCH is set.
inline std::filesystem::path scratch(const std::string& name) {
  struct Root {
    std::filesystem::path path =
        std::filesystem::temp_directory_path() / ("flexarm-tests-" + std::to_string(::getpid()));
    ~Root() {
      std::error_code ec;
      if (!std::getenv("FLEXARM_KEEP_SCRATCH")) std::filesystem::remove_all(path, ec);
    }
  };
  static Root root;
  const std::filesystem::path d = root.path / name;
  std::filesystem::create_directories(root.path);
  std::filesystem::remove_all(d);
  return d;
}

/// EXPECT_PRED_FORMAT3 predicate: ||a - b||_F <= tol, with a, b and a - b printed on failure.
template <typename A, typename B>
::testing::AssertionResult MatricesNear(const char* ea, const char* eb, const char* et, const A& a, const B& b,
                                        double tol) {
  const Eigen::MatrixXd x = a, y = b;
  if (x.rows() != y.rows() || x.cols() != y.cols())
    return ::testing::AssertionFailure() << ea << " is " << x.rows() << "x" << x.cols() << " but " << eb << " is "
                                         << y.rows() << "x" << y.cols();
  const double diff = (x - y).norm();
  if (diff <= tol) return ::testing::AssertionSuccess();
  const Eigen::IOFormat fmt(Eigen::FullPrecision, 0, ", ", "\n", "  [", "]");
  std::ostringstream s;
  s << "||" << ea << " - " << eb << "||_F = " << diff << " > " << et << " = " << tol << "\n"
    << ea << " =\n" << x.format(fmt) << "\n" << eb << " =\n" << y.format(fmt) << "\ndifference =\n"
    << (x - y).format(fmt);
  return ::testing::AssertionFailure() << s.str();
}

}  // namespace flexarm::testing

/// Expects ||a - b||_F <= tol; on failure prints both matrices and the difference.
#define FLEXARM_EXPECT_MATRIX_NEAR(a, b, tol) EXPECT_PRED_FORMAT3(::flexarm::testing::MatricesNear, a, b, tol)

/// Skips the test when `path` is missing, or fails it when FLEXARM_SHARED_DATA is set (the data were
/// promised).
#define FLEXARM_REQUIRE_DATA(path)                                                                           \
  do {                                                                                                       \
    if (!std::filesystem::exists(path)) {                                                                    \
      if (::flexarm::testing::shared_data_required()) FAIL() << "FLEXARM_SHARED_DATA is set but " << (path) \
                                                             << " is missing";                               \
      GTEST_SKIP() << (path) << " not found (set FLEXARM_SHARED_DATA to ../shared/data)";                  \
    }                                                                                                        \
  } while (0)
