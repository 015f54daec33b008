// The solver headers are included here (an adapter file) only to read their version macros.
#include "flexarm/io/versions.hpp"

#include <ceres/version.h>
#include <coin/IpoptConfig.h>
#include <sundials/sundials_config.h>

#include <CLI/Version.hpp>  // the version macros only, not the CLI11 parser
#include <Eigen/Core>
#include <fmt/format.h>
#include <nlohmann/json.hpp>

namespace flexarm {

std::map<std::string, std::string> library_versions() {
  return {
      {"flexarm", FLEXARM_VERSION},
      {"eigen", fmt::format("{}.{}.{}", EIGEN_WORLD_VERSION, EIGEN_MAJOR_VERSION, EIGEN_MINOR_VERSION)},
      {"sundials", SUNDIALS_VERSION},
      {"ipopt", IPOPT_VERSION},
      {"nlopt", FLEXARM_NLOPT_VERSION},
      {"ceres", CERES_VERSION_STRING},
      {"yaml-cpp", FLEXARM_YAML_CPP_VERSION},
      {"cli11", CLI11_VERSION},
      {"nlohmann_json", fmt::format("{}.{}.{}", NLOHMANN_JSON_VERSION_MAJOR, NLOHMANN_JSON_VERSION_MINOR,
                                    NLOHMANN_JSON_VERSION_PATCH)},
      {"fmt", fmt::format("{}.{}.{}", FMT_VERSION / 10000, FMT_VERSION / 100 % 100, FMT_VERSION % 100)},
      {"compiler", fmt::format("{} {}", "gcc", __VERSION__)},
  };
}

std::string versions_json() {
  const nlohmann::json j = library_versions();
  return j.dump(2) + "\n";
}

}  // namespace flexarm
