#pragma once
// Where the tests find ../shared/data: FLEXARM_SHARED_DATA, else the CMake cache variable's value.
#include <cstdlib>
#include <filesystem>

namespace flexarm::testing {

inline std::filesystem::path shared_data() {
  if (const char* env = std::getenv("FLEXARM_SHARED_DATA")) return env;
  return FLEXARM_SHARED_DATA_DEFAULT;
}

}  // namespace flexarm::testing
