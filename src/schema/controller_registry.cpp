#include "flexarm/schema/controller_registry.hpp"

#include "schema/controller_support.hpp"

namespace flexarm {

const std::vector<ControllerKind>& controller_kinds() {
  using namespace io::detail;
  static const std::vector<ControllerKind> kinds{ct_pid_kind(), adaptive_kind(), rl_kind(),       lqr_kind(),
                                                 rl_modal_kind(), pd_kind(),     statespace_kind()};
  return kinds;
}

const ControllerKind* find_controller_kind(const std::string& name) {
  for (const auto& k : controller_kinds())
    if (name == k.name) return &k;
  return nullptr;
}

std::string controller_kind_names(const std::string& separator, bool tunable_only) {
  std::string out;
  for (const auto& k : controller_kinds())
    if (k.tunable || !tunable_only) out += (out.empty() ? "" : separator) + k.name;
  return out;
}

}  // namespace flexarm
