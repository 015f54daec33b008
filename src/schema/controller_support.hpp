#pragma once
// Private to schema: what the controller kinds of src/schema/controllers/ share with the problem reader
// (src/schema/problem.cpp), the controller setup (src/schema/problem_setup.cpp) and the run outputs
// (src/schema/run_output.cpp), where each of these is defined.
#include <array>
#include <initializer_list>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <yaml-cpp/yaml.h>

#include "flexarm/control/arm_lqr.hpp"
#include "flexarm/control/state_estimator.hpp"
#include "flexarm/schema/controller_registry.hpp"
#include "flexarm/io/json.hpp"
#include "flexarm/schema/problem.hpp"
#include "flexarm/schema/problem_setup.hpp"
#include "flexarm/schema/run_output.hpp"
#include "flexarm/io/yaml_reader.hpp"

namespace flexarm::io::detail {

// reading a spec (problem.cpp)
double positive(const YamlReader& r, const std::string& key, std::optional<double> fallback = std::nullopt);
double non_negative(const YamlReader& r, const std::string& key, std::optional<double> fallback = std::nullopt);
std::array<double, 2> pair_with(const YamlReader& r, const std::string& key, std::array<double, 2> fallback,
                                bool strictly_positive);
/// A spec's pair of gains: its key, where it goes, and whether it must be positive (else >= 0).
struct GainPairKey {
  const char* key;
  std::array<double, 2>* value;
  bool strictly_positive;
};
/// Reads each pair given (keeping the current value as the default).
void read_gain_pairs(const YamlReader& r, std::initializer_list<GainPairKey> keys);
/// {key: [a, b], ...} of the pairs.
YAML::Node gain_pairs_node(std::initializer_list<std::pair<const char*, const std::array<double, 2>*>> pairs);
/// joint_rows | rigid
std::string read_inversion(const YamlReader& r, const std::string& fallback);
/// A weight matrix: a list of its diagonal (size entries) or a size x size nested list; symmetric,
/// positive semi-definite (Q) or definite (R).
Mat read_weight(const YamlReader& r, const std::string& key, long size, bool definite);

// writing one (problem.cpp)
template <typename T>
YAML::Node seq(const T& v) {
  YAML::Node n(YAML::NodeType::Sequence);
  for (const auto& x : v) n.push_back(x);
  n.SetStyle(YAML::EmitterStyle::Flow);
  return n;
}
YAML::Node rows(const Mat& M);

// building a controller (problem_setup.cpp)
Vec2 v2(const std::array<double, 2>& a);
Inversion inversion(const std::string& s);
/// The DARE design or an InputError naming the key.
ArmLqr checked_design(const Problem& p, const ArmModel& model, const LqrWeights& w, bool hold_integrated,
                      const char* key);
std::unique_ptr<StateEstimator> estimator(const Problem& p, const ArmModel& model, const ArmLqr& d,
                                          const Vec2& extra_torque_std, bool true_state = false);
/// The distinct payloads of the schedule (the nominal first).
std::vector<PayloadParams> schedule_payloads(const Problem& p);

// a run's outputs (run_output.cpp)
nlohmann::json modal_design(const ArmLqr& d, const StateEstimator& e);
/// "Learned nothing" is not what an ok status suggests: a warning says it.
void warn_if_nothing_accepted(ControllerRun& run);

// the kinds (src/schema/controllers/<name>.cpp), listed in controller_registry.cpp
ControllerKind pd_kind();
ControllerKind ct_pid_kind();
ControllerKind adaptive_kind();
ControllerKind rl_kind();
ControllerKind lqr_kind();
ControllerKind rl_modal_kind();
ControllerKind statespace_kind();

}  // namespace flexarm::io::detail
