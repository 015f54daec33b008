#include "flexarm/core/error.hpp"

namespace flexarm::detail {

void check_failed(const char* expr, const char* file, int line, const std::string& msg) {
  throw InternalError(std::string("internal error: ") + msg + " [check '" + expr + "' failed at " + file +
                      ":" + std::to_string(line) + "]");
}

}  // namespace flexarm::detail
