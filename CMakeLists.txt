cmake_minimum_required(VERSION 3.25)
project(flexarm VERSION 0.1.0 LANGUAGES C CXX
        DESCRIPTION "Design and validation of two-link flexible manipulator control")

option(FLEXARM_BUILD_TESTS "Build the GoogleTest suite" ON)
option(FLEXARM_BUILD_PYTHON "Build the Python module (pybind11, numpy; docs/PYTHON.md)" ON)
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
# Only NLopt's C API is used (src/solvers/nlopt_optimizer.cpp): pkg-config's nlopt, found the same
# way on every architecture (its two CMake configs, nlopt and nlopt_cxx, both answer "NLopt").
pkg_check_modules(NLOPT REQUIRED IMPORTED_TARGET nlopt>=2.7)
find_package(Ceres 2.1 REQUIRED)
include(cmake/flexarm_ceres_blas.cmake)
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
# compile_commands.json: the architecture tests compile with exactly an area's flags (tests/architecture).
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

add_subdirectory(src)
if(FLEXARM_BUILD_PYTHON)
  # Debian's interpreter (its numpy and pytest), not a pyenv or venv python3 first on PATH.
  if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python_EXECUTABLE /usr/bin/python3)
  endif()
  set(PYBIND11_FINDPYTHON ON)
  find_package(Python 3.11 REQUIRED COMPONENTS Interpreter Development.Module)
  find_package(pybind11 2.10 CONFIG REQUIRED)
  add_subdirectory(python)
endif()

# ---- the installable package: find_package(flexarm) gives flexarm::flexarm and one target per area ----
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
get_property(_flexarm_areas GLOBAL PROPERTY FLEXARM_AREAS)
install(TARGETS ${_flexarm_areas} flexarm_flexarm EXPORT flexarmTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(TARGETS flexarm RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY include/flexarm DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
set(FLEXARM_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/flexarm)
install(EXPORT flexarmTargets NAMESPACE flexarm:: DESTINATION ${FLEXARM_CMAKE_DIR})
configure_package_config_file(cmake/flexarmConfig.cmake.in ${PROJECT_BINARY_DIR}/flexarmConfig.cmake
                              INSTALL_DESTINATION ${FLEXARM_CMAKE_DIR})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/flexarmConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/flexarmConfig.cmake ${PROJECT_BINARY_DIR}/flexarmConfigVersion.cmake
              cmake/flexarm_ceres_blas.cmake DESTINATION ${FLEXARM_CMAKE_DIR})

if(FLEXARM_BUILD_TESTS)
  enable_testing()
  find_package(GTest 1.12 REQUIRED)
  add_subdirectory(tests)
endif()
if(FLEXARM_BUILD_BENCHMARKS)
  find_package(benchmark 1.7 REQUIRED)
  add_subdirectory(bench)
endif()
