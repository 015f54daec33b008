cmake_minimum_required(VERSION 3.25)
project(flexarm VERSION 0.1.0 LANGUAGES C CXX
        DESCRIPTION "Design and validation of two-link flexible manipulator control")

option(FLEXARM_BUILD_TESTS "Build the GoogleTest suite" ON)
option(FLEXARM_BUILD_BENCHMARKS "Build the Google Benchmark programs" OFF)
option(FLEXARM_SANITIZE "Build with AddressSanitizer and UBSan" OFF)
set(FLEXARM_SHARED_DATA "${CMAKE_CURRENT_SOURCE_DIR}/../shared/data" CACHE PATH
    "Folder with the shared reference data (DaISy, CAREX/DAREX, RL runs); env FLEXARM_SHARED_DATA overrides")

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# ---- dependencies: Debian 12 packages only (scripts/install-deps.sh) ----
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(SUNDIALS 6.4 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(IPOPT REQUIRED IMPORTED_TARGET ipopt)
# The plain NLopt config is the C-only build; the C++ one lives in nlopt_cxx (STYLE.md trap).
find_package(NLopt 2.7 REQUIRED CONFIG PATHS /usr/lib/x86_64-linux-gnu/cmake/nlopt_cxx NO_DEFAULT_PATH)
find_package(Ceres 2.1 REQUIRED)
find_package(CLI11 CONFIG QUIET)
if(NOT CLI11_FOUND)
  find_path(CLI11_INCLUDE_DIR CLI/CLI.hpp REQUIRED)
  add_library(CLI11::CLI11 INTERFACE IMPORTED)
  target_include_directories(CLI11::CLI11 INTERFACE ${CLI11_INCLUDE_DIR})
endif()
find_package(yaml-cpp 0.7 REQUIRED)
find_package(nlohmann_json 3.11 REQUIRED)
find_package(fmt 9 REQUIRED)
find_package(Threads REQUIRED)
# A fast LAPACK/BLAS: OpenBLAS (the Debian default alternative may be ATLAS).
find_library(FLEXARM_OPENBLAS NAMES openblas REQUIRED)

include(cmake/flexarm_warnings.cmake)

add_subdirectory(src)

if(FLEXARM_BUILD_TESTS)
  enable_testing()
  find_package(GTest 1.12 REQUIRED)
  add_subdirectory(tests)
endif()
if(FLEXARM_BUILD_BENCHMARKS)
  find_package(benchmark 1.7 REQUIRED)
  add_subdirectory(bench)
endif()
