// Problem files: the paper problem's derived values, a lossless resolved round trip, and a clear
// message (file, line, key, value) for each malformed file under tests/data/bad_problems/.
#include "flexarm/schema/problem.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "flexarm/core/error.hpp"
#include "flexarm/io/atomic_output.hpp"

#include "test_support.hpp"

namespace flexarm {
namespace {

const std::string kSource = FLEXARM_SOURCE_DIR;

TEST(Problem, PaperProblemDerivesSectionPropertiesAndKeepsTheDocumentedValues) {
  const Problem p = load_problem(kSource + "/problems/paper.yaml");
  // EI = E w t^3 / 12, rho = density w t.
  EXPECT_NEAR(p.plant.links[0].EI, 2.0684e11 * 0.0762 * std::pow(0.00127, 3) / 12, 1e-12);
  EXPECT_NEAR(p.plant.links[0].EI, 2.690, 5e-4);
  EXPECT_NEAR(p.plant.links[1].EI, 0.4614, 5e-4);
  EXPECT_NEAR(p.plant.links[0].mass_per_length, 0.7597, 5e-5);
  EXPECT_NEAR(p.plant.links[1].mass_per_length, 0.26589, 5e-5);
  // Hub 2 + link 2 + end-effector = Quanser's stage-1 end-effector mass 1.578 kg.
  EXPECT_NEAR(p.plant.hubs[1].mass + p.plant.links[1].mass_per_length * p.plant.links[1].length + p.plant.payload.mass,
              1.578, 1e-3);
  EXPECT_NEAR(p.plant.hubs[0].inertia, 100.0 * 100.0 * 6.28e-6 + 7.361e-4, 1e-6);
  EXPECT_NEAR(p.plant.hubs[1].inertia, 50.0 * 50.0 * 1.03e-6 + 444.55e-6, 1e-6);
  ASSERT_EQ(p.payload_schedule.size(), 2u);  // picked up at 15 s, released at 35 s
  EXPECT_EQ(p.simulation.t_end, 50.0);
  EXPECT_EQ(p.trajectory.sine.amplitude_deg[0], 10.0);
  EXPECT_NEAR(p.plant.actuators.torque_limit(0), 8.925, 1e-12);
}

TEST(Problem, ResolvedYamlRoundTripsExactly) {
  const Problem p = load_problem(kSource + "/problems/paper.yaml");
  const auto dir = flexarm::testing::scratch("problem_roundtrip");
  std::filesystem::create_directories(dir);
  const auto file = dir / "resolved.yaml";
  write_file_atomic(file, to_yaml(p));
  const Problem q = load_problem(file.string());
  for (size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(q.plant.links[i].EI, p.plant.links[i].EI);
    EXPECT_EQ(q.plant.links[i].mass_per_length, p.plant.links[i].mass_per_length);
    EXPECT_EQ(q.plant.links[i].modes, p.plant.links[i].modes);
    EXPECT_EQ(q.plant.hubs[i].mass, p.plant.hubs[i].mass);
    EXPECT_EQ(q.plant.actuators.gear_ratio[i], p.plant.actuators.gear_ratio[i]);
  }
  EXPECT_EQ(q.name, p.name);
  EXPECT_EQ(q.seed, p.seed);
  ASSERT_EQ(q.payload_schedule.size(), p.payload_schedule.size());
  for (size_t i = 0; i < p.payload_schedule.size(); ++i) {
    EXPECT_EQ(q.payload_schedule[i].t, p.payload_schedule[i].t);
    EXPECT_EQ(q.payload_schedule[i].payload.mass, p.payload_schedule[i].payload.mass);
  }
  EXPECT_EQ(q.simulation.rtol, p.simulation.rtol);
  EXPECT_EQ(q.simulation.method, p.simulation.method);
  EXPECT_EQ(q.controllers.ct_pid.kp, p.controllers.ct_pid.kp);
  EXPECT_EQ(q.controllers.rl.K0_kd, p.controllers.rl.K0_kd);
  EXPECT_EQ(q.controllers.run, p.controllers.run);
  EXPECT_EQ(q.plant.inertia_expansion, InertiaExpansion::kConsistent);
  // And the resolved text of the resolved problem is the same text (a fixed point), but for the
  // comment line naming the source.
  auto body = [](const std::string& s) { return s.substr(s.find('\n') + 1); };
  EXPECT_EQ(body(to_yaml(q)).substr(body(to_yaml(q)).find("name:")), body(to_yaml(p)).substr(body(to_yaml(p)).find("name:")));
}

TEST(Problem, TheLiteralDeLucaSicilianoExpansionIsChosenAndKeptInTheResolvedProblem) {
  const Problem p = load_problem(kSource + "/problems/deluca_siciliano_literal.yaml");
  EXPECT_EQ(p.plant.inertia_expansion, InertiaExpansion::kDeLucaSiciliano);
  EXPECT_NE(to_yaml(p).find("inertia_expansion: de_luca_siciliano"), std::string::npos);
  const auto dir = flexarm::testing::scratch("problem_expansion");
  std::filesystem::create_directories(dir);
  write_file_atomic(dir / "resolved.yaml", to_yaml(p));
  EXPECT_EQ(load_problem((dir / "resolved.yaml").string()).plant.inertia_expansion, InertiaExpansion::kDeLucaSiciliano);
  std::filesystem::remove_all(dir);
}

TEST(Problem, DefaultsAreFilledIn) {
  const Problem p = load_problem(kSource + "/problems/deluca_siciliano.yaml");
  EXPECT_EQ(p.plant.damping.modal_zeta, 0.0);
  EXPECT_EQ(p.simulation.method, "hold_dp5");
  EXPECT_TRUE(p.payload_schedule.empty());
  EXPECT_EQ(p.controllers.run, std::vector<std::string>{"none"});
}

struct BadCase {
  const char* file;
  std::vector<std::string> expected;  // substrings the message must contain
};
void PrintTo(const BadCase& c, std::ostream* os) { *os << c.file; }

class BadProblem : public ::testing::TestWithParam<BadCase> {};

TEST_P(BadProblem, GivesAClearMessage) {
  const auto& c = GetParam();
  const std::string path = kSource + "/tests/data/bad_problems/" + c.file;
  try {
    load_problem(path);
    FAIL() << "no error for " << c.file;
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(c.file), std::string::npos) << msg;
    for (const auto& s : c.expected) EXPECT_NE(msg.find(s), std::string::npos) << "missing '" << s << "' in: " << msg;
  }
}

INSTANTIATE_TEST_SUITE_P(
    Files, BadProblem,
    ::testing::Values(
        BadCase{"negative_EI.yaml", {":4:", "plant.links[1].EI", "must be in [1e-06, 1e+09] N m^2", "-1"}},
        BadCase{"unknown_key.yaml", {":5:", "plant.payload.inertai", "unknown key 'inertai'", "inertia"}},
        BadCase{"wrong_type.yaml", {":3:", "plant.links[0].length", "must be a number", "half a metre"}},
        BadCase{"missing_links.yaml", {":2:", "key 'plant'", "missing required key 'links'"}},
        BadCase{"three_links.yaml", {":3:", "plant.links", "exactly 2 entries, got 3"}},
        BadCase{"nan_length.yaml", {":3:", "plant.links[0].length", "finite", ".nan"}},
        BadCase{"inf_mass.yaml", {":3:", "plant.links[0].mass_per_length", "finite", ".inf"}},
        BadCase{"too_many_modes.yaml", {":3:", "plant.links[0].modes", "0 (rigid link) to 4", "5"}},
        BadCase{"fractional_modes.yaml", {":4:", "plant.links[1].modes", "integer", "1.5"}},
        BadCase{"ei_and_material.yaml", {":3:", "plant.links[0]", "not both"}},
        BadCase{"material_without_section.yaml", {":3:", "plant.links[0]", "missing required key 'section'"}},
        BadCase{"negative_hub_inertia.yaml", {":7:", "plant.hubs[1].inertia", "[0, 10000] kg m^2", "-0.1"}},
        BadCase{"unsorted_schedule.yaml", {":8:", "payload_schedule[2].t", "increase strictly", "10"}},
        BadCase{"negative_payload.yaml", {":7:", "payload_schedule[1].mass", "[0, 10000] kg", "-0.2"}},
        BadCase{"zero_control_period.yaml", {":5:", "simulation.control_period", "must be positive", "0"}},
        BadCase{"rtol_too_big.yaml", {":5:", "simulation.rtol", "< 1", "2"}},
        BadCase{"syntax_error.yaml", {":4:", "YAML syntax error"}},
        BadCase{"empty.yaml", {"empty"}},
        BadCase{"not_a_map.yaml", {":1:", "must be a map"}},
        BadCase{"trajectory_beyond_limits.yaml", {":5:", "trajectory.amplitude_deg", "573", "limit of 90"}},
        BadCase{"unknown_controller.yaml", {":6:", "controllers.fuzzy", "unknown key 'fuzzy'", "ct_pid"}},
        BadCase{"rl_K0_not_stabilising.yaml", {":6:", "controllers.rl", "K0 does not stabilise"}},
        BadCase{"ct_pid_negative_gain.yaml", {":6:", "controllers.ct_pid.kp[1]", "must be positive", "-5"}},
        BadCase{"ct_pid_integral_unstable.yaml", {":6:", "controllers.ct_pid.ki[0]", "20000"}},
        BadCase{"tip_trajectory_unreachable.yaml", {":5:", "trajectory", "out of reach", "t = "}},
        BadCase{"run_undefined_controller.yaml", {":7:", "run.controllers[1]", "'rl' is not a controller defined"}},
        BadCase{"rl_period_not_multiple.yaml", {":6:", "controllers.rl", "period must be a positive multiple", "0.0015"}},
        BadCase{"initial_state_wrong_length.yaml", {":5:", "initial_state.q", "exactly 5 entries, got 6"}},
        BadCase{"efficiency_above_one.yaml", {":5:", "plant.actuators.efficiency", "1.5"}},
        BadCase{"gear_ratio_scalar.yaml", {":5:", "plant.actuators.gear_ratio", "must be a list"}},
        BadCase{"unknown_section.yaml", {":5:", "unknown key 'simulaton'", "simulation"}},
        BadCase{"duplicate_key.yaml", {":3:", "plant.links[0].length", "appears twice", "first at"}},
        BadCase{"second_document.yaml", {":5:1:", "second YAML document"}},
        BadCase{"stray_comma.yaml", {":3:1:", "YAML syntax error", "unexpected ','"}},
        BadCase{"hex_number.yaml", {":3:", "plant.links[0].EI", "decimal", "0x10"}},
        BadCase{"octal_seed.yaml", {":1:", "seed", "leading zeros", "010"}},
        BadCase{"map_as_key.yaml", {":5:", "plant", "plain name"}},
        // Physical ranges (problems/README.md): absurd values are refused before they become a 1e148 Hz mode.
        BadCase{"tiny_EI.yaml", {":3:", "plant.links[0].EI", "[1e-06, 1e+09] N m^2", "1e-300"}},
        BadCase{"huge_length.yaml", {":3:", "plant.links[0].length", "[0.001, 100] m", "1e+308"}},
        BadCase{"huge_hub_inertia.yaml", {":6:", "plant.hubs[0].inertia", "[0, 10000] kg m^2", "1e+308"}},
        BadCase{"huge_payload.yaml", {":5:", "plant.payload.mass", "[0, 10000] kg", "1e+30"}},
        BadCase{"zero_joint_limit.yaml", {":5:", "plant.joint_limits_deg[1]", "(0, 180] deg", "got 0"}},
        BadCase{"tiny_section.yaml", {":3:", "plant.links[0].section.thickness", "[1e-06, 1] m", "1e-300"}},
        BadCase{"huge_current.yaml", {":5:", "plant.actuators.max_current[0]", "[1e-06, 10000] A", "1e+300"}},
        BadCase{"initial_angle_beyond_limit.yaml", {":6:", "initial_state.q", "joint 1 is 100 rad", "+-90 deg"}},
        BadCase{"non_utf8_name.yaml", {":1:12:", "not valid UTF-8", "0xFF"}},
        BadCase{"unknown_inertia_expansion.yaml",
                {":4:", "plant.inertia_expansion", "'consistent' or 'de_luca_siciliano'", "literal"}}),
    [](const ::testing::TestParamInfo<BadCase>& param_info) {
      std::string n = param_info.param.file;
      return n.substr(0, n.find('.'));
    });

TEST(Problem, MissingFileIsAnInputError) {
  EXPECT_THROW(load_problem(kSource + "/problems/does_not_exist.yaml"), InputError);
}

}  // namespace
}  // namespace flexarm

#include "flexarm/schema/problem_keys.hpp"
#include "flexarm/model/arm_model.hpp"

namespace flexarm {
namespace {

TEST(ProblemKeys, ValuesAreReadAndSetByKeyPathAndRevalidated) {
  const Problem p = load_problem(std::string(FLEXARM_SOURCE_DIR) + "/problems/paper.yaml");
  EXPECT_EQ(problem_value(p, "plant.links[0].EI"), p.plant.links[0].EI);
  EXPECT_EQ(problem_value(p, "controllers.ct_pid.kp[1]"), p.controllers.ct_pid.kp[1]);
  // A default the file does not spell out is addressable (the resolved problem has it).
  EXPECT_EQ(problem_value(p, "plant.damping.modal_zeta"), p.plant.damping.modal_zeta);
  // Four times the stiffness doubles every clamped-mass frequency of that link (omega ~ sqrt(EI)).
  const Problem q = with_problem_values(p, {{"plant.links[0].EI", 4 * p.plant.links[0].EI},
                                           {"controllers.ct_pid.kp[1]", 123.5}});
  EXPECT_DOUBLE_EQ(q.plant.links[0].EI, 4 * p.plant.links[0].EI);
  EXPECT_EQ(q.controllers.ct_pid.kp[1], 123.5);
  const ArmModel a(p.plant), b(q.plant);
  for (int j = 0; j < a.n_modes(0); ++j)
    EXPECT_NEAR(b.modes(0).freq_hz[static_cast<size_t>(j)] / a.modes(0).freq_hz[static_cast<size_t>(j)], 2.0, 1e-9);
  EXPECT_EQ(b.modes(1).freq_hz, a.modes(1).freq_hz);  // link 2 untouched
}

TEST(ProblemKeys, BadKeysAndValuesNameTheKey) {
  const Problem p = load_problem(std::string(FLEXARM_SOURCE_DIR) + "/problems/paper.yaml");
  auto message = [&](const std::string& key, double v) {
    try {
      (void)with_problem_values(p, {{key, v}});
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message("plant.links[0].stiffness", 1).find("'plant.links[0].stiffness' is not in the problem"), std::string::npos);
  EXPECT_NE(message("plant.links[5].EI", 1).find("has no item [5]"), std::string::npos);
  EXPECT_NE(message("controllers.ct_pid.inversion", 1).find("is not a number"), std::string::npos);
  EXPECT_NE(message("plant.links[0", 1).find("unclosed"), std::string::npos);
  // A value the problem's own validation refuses: the message names the key and the value.
  const std::string neg = message("plant.links[0].EI", -2);
  EXPECT_NE(neg.find("plant.links[0].EI = -2"), std::string::npos) << neg;
  EXPECT_NE(neg.find("EI"), std::string::npos) << neg;
}

// --set KEY=VALUE: any value of the resolved problem, YAML text, re-validated; a number stays a number.
TEST(ProblemKeys, SettingsReplaceAnyValueAndAreRevalidated) {
  const Problem p = load_problem(kSource + "/problems/paper.yaml");
  const Problem q = with_problem_settings(p, {parse_problem_setting("plant.payload.mass=0.5"),
                                              parse_problem_setting("controllers.ct_pid.kp=[200, 300]"),
                                              parse_problem_setting("simulation.method=bdf"),
                                              parse_problem_setting("payload_schedule=[]")});
  EXPECT_EQ(q.plant.payload.mass, 0.5);
  EXPECT_EQ(q.controllers.ct_pid.kp[0], 200.0);
  EXPECT_EQ(q.controllers.ct_pid.kp[1], 300.0);
  EXPECT_NE(q.simulation.method, p.simulation.method);
  EXPECT_TRUE(q.payload_schedule.empty());
  // The payload set takes effect: the schedule's payload before its first step and the mode basis.
  const Problem r = with_problem_settings(p, {parse_problem_setting("plant.payload.mass=0.5")});
  EXPECT_EQ(r.schedule().at(0.0).mass, 0.5);
  EXPECT_EQ(ArmModel(r.plant).modes(1).spec.tip_mass, 0.5);
  EXPECT_EQ(r.schedule().at(20.0).mass, 0.357);  // the file's pick-up step still applies from 15 s

  auto message = [&](const std::string& text) {
    try {
      (void)with_problem_settings(p, {parse_problem_setting(text)});
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message("plant.payload.mass").find("expected KEY=VALUE"), std::string::npos);
  EXPECT_NE(message("=3").find("expected KEY=VALUE"), std::string::npos);
  EXPECT_NE(message("plant.payload.mass=heavy").find("holds a number"), std::string::npos);
  EXPECT_NE(message("plant.payload.mass=.nan").find("not a finite number"), std::string::npos);
  EXPECT_NE(message("plant.payload.weight=1").find("'plant.payload.weight' is not in the problem"), std::string::npos);
  EXPECT_NE(message("controllers.ct_pid.kp=5").find("holds a list"), std::string::npos);
  const std::string bad = message("simulation.method=rk99");
  EXPECT_NE(bad.find("simulation.method = rk99"), std::string::npos) << bad;
  EXPECT_NE(bad.find("rk99"), std::string::npos) << bad;
}

// plant.payload is the payload until the first step: a t = 0 step that differs gives it twice.
TEST(ProblemKeys, APayloadGivenTwiceIsRefusedNamingBoth) {
  const Problem p = load_problem(kSource + "/problems/paper.yaml");
  auto message = [&](const std::vector<ProblemSetting>& s) {
    try {
      (void)with_problem_settings(p, s);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  const std::string twice = message({{"payload_schedule", "[{t: 0, mass: 0.3}, {t: 15, mass: 0.5}]"}});
  EXPECT_NE(twice.find("given twice"), std::string::npos) << twice;
  EXPECT_NE(twice.find("payload_schedule[0]"), std::string::npos) << twice;
  EXPECT_NE(twice.find("plant.payload"), std::string::npos) << twice;
  EXPECT_NE(twice.find("0.3"), std::string::npos) << twice;
  EXPECT_NE(twice.find("0.157"), std::string::npos) << twice;
  // Equal values are one payload said twice, not two.
  EXPECT_EQ(message({{"payload_schedule", "[{t: 0, mass: 0.157}, {t: 15, mass: 0.5}]"}}), "no error");
  EXPECT_EQ(message({{"payload_schedule", "[{t: 0, mass: 0.3}]"}, {"plant.payload.mass", "0.3"}}), "no error");
}

}  // namespace
}  // namespace flexarm

#include "flexarm/simulation/controller.hpp"
#include "flexarm/schema/controller_registry.hpp"
#include "flexarm/schema/problem_setup.hpp"

namespace flexarm {
namespace {

// The registry is the one list of controllers: names unique, every kind defined by the paper's problem,
// its spec written as it is read (the resolved YAML loads back to the same text), and the controller it
// builds answers to the kind's name (the run outputs find the kind by Controller::name()).
TEST(ControllerRegistry, EveryKindReadsBackWhatItWritesAndBuildsTheControllerOfItsName) {
  const Problem p = load_problem(kSource + "/problems/paper.yaml");
  const ArmModel model(p.plant);
  const std::string once = to_yaml(p);
  auto body = [](const std::string& yaml) { return yaml.substr(yaml.find("\nname:")); };  // past the # header
  EXPECT_EQ(body(to_yaml(load_problem_text(once, "resolved paper.yaml"))), body(once));
  // The one kind that needs sensor readings is defined by the experiment (encoders, strain gauges).
  const Problem experiment = load_problem(kSource + "/problems/experiment.yaml");
  const ArmModel e_model(experiment.plant);
  const std::string e_once = to_yaml(experiment);
  EXPECT_EQ(body(to_yaml(load_problem_text(e_once, "resolved experiment.yaml"))), body(e_once));
  std::set<std::string> names;
  for (const auto& k : controller_kinds()) {
    SCOPED_TRACE(k.name);
    const bool paper = std::string(k.name) != "statespace";
    const Problem& q = paper ? p : experiment;
    EXPECT_TRUE(names.insert(k.name).second) << "twice";
    EXPECT_TRUE(q.controllers.defines(k.name));
    EXPECT_NE((paper ? once : e_once).find(std::string("  ") + k.name + ":"), std::string::npos);
    EXPECT_EQ(find_controller_kind(k.name), &k);
    EXPECT_EQ(make_controller(k.name, q, paper ? model : e_model)->name(), k.name);
    EXPECT_NE(controller_kind_names(" | ").find(k.name), std::string::npos);
    EXPECT_EQ(controller_kind_names(", ", true).find(k.name) != std::string::npos, k.tunable);
  }
  EXPECT_EQ(names.size(), 7u);
  EXPECT_EQ(find_controller_kind("none"), nullptr);
  EXPECT_EQ(p.controllers.defined().front(), controller_kinds().front().name);
  // a name that is no kind is refused where it is read, naming the kinds
  try {
    std::string bad = once;
    bad.insert(bad.find("controllers:\n") + 13, "  pid: {kp: [1, 1]}\n");
    (void)load_problem_text(bad, "inline");
    ADD_FAILURE() << "accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("unknown key 'pid'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(controller_kind_names(", ")), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace flexarm
