#include "flexarm/schema/problem.hpp"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <numbers>
#include <sstream>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <yaml-cpp/yaml.h>

#include "flexarm/core/error.hpp"
#include "flexarm/schema/controller_registry.hpp"
#include "flexarm/io/yaml_reader.hpp"
#include "schema/controller_support.hpp"

namespace flexarm {
namespace io::detail {

double positive(const YamlReader& r, const std::string& key, std::optional<double> fallback) {
  const double v = r.get_double(key, fallback);
  if (!(v > 0.0)) r.child(key).fail(fmt::format("must be positive, got {}", v));
  return v;
}
double non_negative(const YamlReader& r, const std::string& key, std::optional<double> fallback) {
  const double v = r.get_double(key, fallback);
  if (!(v >= 0.0)) r.child(key).fail(fmt::format("must be >= 0, got {}", v));
  return v;
}
std::array<double, 2> pair_with(const YamlReader& r, const std::string& key, std::array<double, 2> fallback,
                                bool strictly_positive) {
  const auto v = r.get_pair(key, fallback);
  for (int i = 0; i < 2; ++i) {
    const double x = v[static_cast<size_t>(i)];
    if (strictly_positive ? !(x > 0.0) : !(x >= 0.0))
      r.child(key).item(static_cast<size_t>(i)).fail(
          fmt::format("must be {}, got {}", strictly_positive ? "positive" : ">= 0", x));
  }
  return v;
}

void read_gain_pairs(const YamlReader& r, std::initializer_list<GainPairKey> keys) {
  for (const auto& k : keys) *k.value = pair_with(r, k.key, *k.value, k.strictly_positive);
}

YAML::Node gain_pairs_node(std::initializer_list<std::pair<const char*, const std::array<double, 2>*>> pairs) {
  YAML::Node n(YAML::NodeType::Map);
  for (const auto& [key, value] : pairs) n[key] = seq(*value);
  return n;
}

std::string read_inversion(const YamlReader& r, const std::string& fallback) {
  const std::string v = r.get_string("inversion", fallback);
  if (v != "joint_rows" && v != "rigid") r.child("inversion").fail(fmt::format("must be 'joint_rows' or 'rigid', got '{}'", v));
  return v;
}

/// A weight matrix: a list of its diagonal (size entries) or a size x size nested list; symmetric,
/// positive semi-definite (Q) or definite (R).
Mat read_weight(const YamlReader& r, const std::string& key, long size, bool definite) {
  const YamlReader w = r.child(key);
  w.expect_sequence();
  Mat M;
  if (w.size() > 0 && w.item(0).is_sequence()) {
    M = r.get_matrix(key);
    if (M.rows() != size || M.cols() != size)
      w.fail(fmt::format("is {}x{}, expected {}x{} (or a list of the {} diagonal entries)", M.rows(), M.cols(), size,
                         size, size));
    if ((M - M.transpose()).norm() > 1e-12 * std::max(1.0, M.norm())) w.fail("must be symmetric");
  } else {
    const auto d = r.get_doubles(key, size);
    M = Eigen::Map<const Vec>(d.data(), size).asDiagonal();
  }
  const double lmin = Eigen::SelfAdjointEigenSolver<Mat>(M).eigenvalues().minCoeff();
  if (definite ? !(lmin > 0) : lmin < -1e-12 * std::max(1.0, M.norm()))
    w.fail(fmt::format("must be positive {}definite (smallest eigenvalue {:.3g})", definite ? "" : "semi-", lmin));
  return M;
}

YAML::Node rows(const Mat& M) {
  YAML::Node n(YAML::NodeType::Sequence);
  for (Eigen::Index i = 0; i < M.rows(); ++i) {
    std::vector<double> row;
    for (Eigen::Index j = 0; j < M.cols(); ++j) row.push_back(M(i, j));
    n.push_back(seq(row));
  }
  return n;
}

}  // namespace io::detail

namespace {

using io::YamlReader;
using namespace io::detail;

/// The physical ranges a plant value must lie in (SI units; problems/README.md "Physical ranges").
/// Wide enough for any arm from a 1 mm MEMS cantilever to a 100 m boom, narrow enough that a typo
/// (EI 1e-300, an inertia of 1e308) is refused before it becomes a 1e148 Hz mode or a NaN.
struct PhysicalRange {
  double lo, hi;
  bool lo_open;  ///< lo itself refused (a length of 0), else allowed (a massless hub)
  const char* unit;
};
constexpr PhysicalRange kLength{1e-3, 100.0, false, "m"};
constexpr PhysicalRange kBendingStiffness{1e-6, 1e9, false, "N m^2"};
constexpr PhysicalRange kMassPerLength{1e-6, 1e4, false, "kg/m"};
constexpr PhysicalRange kYoungsModulus{1e5, 1e13, false, "Pa"};
constexpr PhysicalRange kDensity{1.0, 1e5, false, "kg/m^3"};
constexpr PhysicalRange kSectionSize{1e-6, 1.0, false, "m"};
constexpr PhysicalRange kMass{0.0, 1e4, false, "kg"};
constexpr PhysicalRange kInertia{0.0, 1e4, false, "kg m^2"};
constexpr PhysicalRange kViscous{0.0, 1e6, false, "N m s/rad"};
constexpr PhysicalRange kGearRatio{1e-3, 1e5, false, ""};
constexpr PhysicalRange kTorqueConstant{1e-6, 1e3, false, "N m/A"};
constexpr PhysicalRange kCurrent{1e-6, 1e4, false, "A"};
constexpr PhysicalRange kJointLimit{0.0, 180.0, true, "deg"};

std::string range_text(const PhysicalRange& g) {
  return fmt::format("{}{:g}, {:g}]{}{}", g.lo_open ? "(" : "[", g.lo, g.hi, g.unit[0] ? " " : "", g.unit);
}
void check_range(const YamlReader& at, double v, const PhysicalRange& g) {
  const bool above_lo = g.lo_open ? v > g.lo : v >= g.lo;
  if (!above_lo || !(v <= g.hi))
    at.fail(fmt::format("must be in {} (the physical range flexarm accepts), got {}", range_text(g), v));
}
double ranged(const YamlReader& r, const std::string& key, const PhysicalRange& g,
              std::optional<double> fallback = std::nullopt) {
  const double v = r.get_double(key, fallback);
  if (r.has(key)) check_range(r.child(key), v, g);
  return v;
}
std::array<double, 2> ranged_pair(const YamlReader& r, const std::string& key, const PhysicalRange& g,
                                  std::array<double, 2> fallback) {
  const auto v = r.get_pair(key, fallback);
  if (r.has(key))
    for (size_t i = 0; i < 2; ++i) check_range(r.child(key).item(i), v[i], g);
  return v;
}

void read_link(const YamlReader& r, LinkParams& link, LinkSectionSpec& sec) {
  r.expect_map({"length", "mass_per_length", "EI", "modes", "E", "density", "section"});
  link.length = ranged(r, "length", kLength);
  const long modes = r.get_integer("modes", 2);
  if (modes < 0 || modes > 4)
    r.child("modes").fail(fmt::format("must be an integer from 0 (rigid link) to 4, got {}", modes));
  link.modes = static_cast<int>(modes);
  const bool direct = r.has("EI") || r.has("mass_per_length");
  const bool material = r.has("E") || r.has("density") || r.has("section");
  if (direct && material)
    r.fail("give either EI and mass_per_length, or E, density and section, not both");
  if (material) {
    sec.given = true;
    sec.E = ranged(r, "E", kYoungsModulus);
    sec.density = ranged(r, "density", kDensity);
    const YamlReader s = r.child("section");
    s.expect_map({"width", "thickness"});
    sec.width = ranged(s, "width", kSectionSize);
    sec.thickness = ranged(s, "thickness", kSectionSize);
    // Bending in the plane of motion: the thin dimension (thickness) lies in that plane.
    link.EI = sec.E * sec.width * std::pow(sec.thickness, 3) / 12.0;
    link.mass_per_length = sec.density * sec.width * sec.thickness;
  } else {
    link.EI = ranged(r, "EI", kBendingStiffness);
    link.mass_per_length = ranged(r, "mass_per_length", kMassPerLength);
  }
}

/// The plant's keys into `a` (its values are the defaults). `links_required`: false for an overlay
/// (controller_model), which keeps the links it does not give.
void read_plant_into(const YamlReader& r, ArmParams& a, std::array<LinkSectionSpec, 2>& sections, bool links_required) {
  r.expect_map({"links", "hubs", "payload", "damping", "actuators", "joint_limits_deg", "inertia_expansion"});
  const std::string expansion = r.get_string("inertia_expansion", to_string(a.inertia_expansion));
  if (expansion == "consistent")
    a.inertia_expansion = InertiaExpansion::kConsistent;
  else if (expansion == "de_luca_siciliano")
    a.inertia_expansion = InertiaExpansion::kDeLucaSiciliano;
  else
    r.child("inertia_expansion").fail(fmt::format("must be 'consistent' or 'de_luca_siciliano', got '{}'", expansion));
  if (links_required || r.has("links")) {
    const YamlReader links = r.child("links");
    links.expect_sequence(2);
    for (size_t i = 0; i < 2; ++i) read_link(links.item(i), a.links[i], sections[i]);
  }
  if (r.has("hubs")) {
    const YamlReader hubs = r.child("hubs");
    hubs.expect_sequence(2);
    for (size_t i = 0; i < 2; ++i) {
      const YamlReader h = hubs.item(i);
      h.expect_map({"mass", "inertia", "stator_inertia"});
      a.hubs[i].mass = ranged(h, "mass", kMass, a.hubs[i].mass);
      a.hubs[i].inertia = ranged(h, "inertia", kInertia, a.hubs[i].inertia);
      a.hubs[i].stator_inertia = ranged(h, "stator_inertia", kInertia, a.hubs[i].stator_inertia);
    }
  }
  if (r.has("payload")) {
    const YamlReader pl = r.child("payload");
    pl.expect_map({"mass", "inertia"});
    a.payload.mass = ranged(pl, "mass", kMass, a.payload.mass);
    a.payload.inertia = ranged(pl, "inertia", kInertia, a.payload.inertia);
  }
  if (r.has("damping")) {
    const YamlReader d = r.child("damping");
    d.expect_map({"modal_zeta", "joint_viscous"});
    a.damping.modal_zeta = non_negative(d, "modal_zeta", a.damping.modal_zeta);
    if (a.damping.modal_zeta >= 1.0)
      d.child("modal_zeta").fail(fmt::format("must be < 1 (an underdamped structure), got {}", a.damping.modal_zeta));
    a.damping.joint_viscous = ranged_pair(d, "joint_viscous", kViscous, a.damping.joint_viscous);
  }
  if (r.has("actuators")) {
    const YamlReader act = r.child("actuators");
    act.expect_map({"gear_ratio", "torque_constant", "max_current", "efficiency"});
    a.actuators.gear_ratio = ranged_pair(act, "gear_ratio", kGearRatio, a.actuators.gear_ratio);
    a.actuators.torque_constant = ranged_pair(act, "torque_constant", kTorqueConstant, a.actuators.torque_constant);
    a.actuators.max_current = ranged_pair(act, "max_current", kCurrent, a.actuators.max_current);
    a.actuators.efficiency = positive(act, "efficiency", a.actuators.efficiency);
    if (a.actuators.efficiency > 1.0)
      act.child("efficiency").fail(fmt::format("must be in (0, 1], got {}", a.actuators.efficiency));
  }
  a.joint_limits_deg = ranged_pair(r, "joint_limits_deg", kJointLimit, a.joint_limits_deg);
}

void read_plant(const YamlReader& r, Problem& p) { read_plant_into(r, p.plant, p.sections, true); }

/// controller_model: a partial plant over the plant, the model the controllers are designed on.
void read_controller_model(const YamlReader& r, Problem& p) {
  ArmParams a = p.plant;
  std::array<LinkSectionSpec, 2> sections{};
  read_plant_into(r, a, sections, false);
  for (size_t i = 0; i < 2; ++i)
    if (a.links[i].modes != p.plant.links[i].modes)
      r.fail(fmt::format("links[{}] has {} modes in the controller model and {} in the plant: the controllers' state "
                         "must be the plant's (give the same modes)",
                         i, a.links[i].modes, p.plant.links[i].modes));
  p.controller_model = a;
}

void read_schedule(const YamlReader& r, Problem& p) {
  r.expect_sequence();
  double last_t = -1.0;
  for (size_t i = 0; i < r.size(); ++i) {
    const YamlReader s = r.item(i);
    s.expect_map({"t", "mass", "inertia"});
    PayloadStep step;
    step.t = non_negative(s, "t");
    if (step.t <= last_t) s.child("t").fail(fmt::format("step times must increase strictly, got {} after {}", step.t, last_t));
    last_t = step.t;
    step.payload.mass = ranged(s, "mass", kMass);
    // Default inertia: the nominal payload's, scaled with the mass (a body of the same shape).
    const double nominal_ratio = p.plant.payload.mass > 0 ? p.plant.payload.inertia / p.plant.payload.mass : 0.0;
    step.payload.inertia = ranged(s, "inertia", kInertia, nominal_ratio * step.payload.mass);
    // plant.payload is the payload until the first step (and the mode-shape basis): a step at t = 0
    // that differs gives the initial payload twice, and one of the two would be silently ignored.
    if (step.t == 0.0 && (step.payload.mass != p.plant.payload.mass || step.payload.inertia != p.plant.payload.inertia))
      s.fail(fmt::format("the payload is given twice: this step at t = 0 carries {} kg ({} kg m^2) while plant.payload "
                         "is {} kg ({} kg m^2), the payload until the first step; drop the t = 0 step or make the two equal",
                         step.payload.mass, step.payload.inertia, p.plant.payload.mass, p.plant.payload.inertia));
    p.payload_schedule.push_back(step);
  }
}

void read_simulation(const YamlReader& r, Problem& p) {
  r.expect_map({"t_end", "control_period", "rtol", "atol", "output_period", "jacobian", "saturate",
                "reinit_torque_jump", "max_steps", "method", "nonlinear_solver", "warm_restart"});
  auto& s = p.simulation;
  s.t_end = positive(r, "t_end", s.t_end);
  s.control_period = positive(r, "control_period", s.control_period);
  s.rtol = positive(r, "rtol", s.rtol);
  if (s.rtol >= 1.0) r.child("rtol").fail(fmt::format("must be < 1, got {}", s.rtol));
  s.atol = positive(r, "atol", s.atol);
  s.output_period = positive(r, "output_period", s.output_period);
  if (s.control_period > s.t_end)
    r.child("control_period").fail(fmt::format("must not exceed t_end = {}, got {}", s.t_end, s.control_period));
  // Counts that fit: a float-to-integer overflow would simulate nothing and report ok.
  auto at = [&](const char* key) { return r.has(key) ? r.child(key) : r.child("t_end"); };
  if (s.t_end / s.control_period > SimulationOptions::kMaxSamples)
    at("control_period")
        .fail(fmt::format("gives {:.3g} samples over t_end = {} s: at most {:.0e} (got control_period {})",
                          s.t_end / s.control_period, s.t_end, SimulationOptions::kMaxSamples, s.control_period));
  if (s.t_end / s.output_period > SimulationOptions::kMaxOutputRows)
    at("output_period")
        .fail(fmt::format("gives {:.3g} log rows over t_end = {} s: at most {:.0e} (got output_period {})",
                          s.t_end / s.output_period, s.t_end, SimulationOptions::kMaxOutputRows, s.output_period));
  const std::string jac = r.get_string("jacobian", "analytic");
  if (jac != "analytic" && jac != "difference_quotient")
    r.child("jacobian").fail(fmt::format("must be 'analytic' or 'difference_quotient', got '{}'", jac));
  s.analytic_jacobian = jac == "analytic";
  s.method = r.get_string("method", s.method);
  if (std::find(simulation_methods().begin(), simulation_methods().end(), s.method) == simulation_methods().end())
    r.child("method").fail(fmt::format("must be one of {}, got '{}'", fmt::join(simulation_methods(), ", "), s.method));
  s.nonlinear_solver = r.get_string("nonlinear_solver", s.nonlinear_solver);
  if (s.nonlinear_solver != "newton" && s.nonlinear_solver != "fixed_point")
    r.child("nonlinear_solver").fail(fmt::format("must be 'newton' or 'fixed_point', got '{}'", s.nonlinear_solver));
  s.warm_restart = r.get_bool("warm_restart", s.warm_restart);
  s.saturate = r.get_bool("saturate", s.saturate);
  s.reinit_torque_jump = non_negative(r, "reinit_torque_jump", s.reinit_torque_jump);
  s.max_steps = r.get_integer("max_steps", s.max_steps);
  if (s.max_steps < 1) r.child("max_steps").fail(fmt::format("must be >= 1, got {}", s.max_steps));
}

void read_trajectory(const YamlReader& r, Problem& p) {
  auto& T = p.trajectory;
  T.type = r.get_string("type", "sine");
  if (T.type == "sine") {
    r.expect_map({"type", "amplitude_deg", "omega", "offset_deg"});
    auto& t = T.sine;
    t.amplitude_deg = pair_with(r, "amplitude_deg", t.amplitude_deg, false);
    t.omega = pair_with(r, "omega", t.omega, false);
    t.offset_deg = r.get_pair("offset_deg", t.offset_deg);
    for (size_t i = 0; i < 2; ++i) {
      const double peak = std::abs(t.offset_deg[i]) + t.amplitude_deg[i];
      if (peak > p.plant.joint_limits_deg[i])
        r.child("amplitude_deg").fail(fmt::format("joint {} would reach {} deg, beyond its limit of {} deg", i + 1,
                                                  peak, p.plant.joint_limits_deg[i]));
    }
  } else if (T.type == "tip_sine") {
    r.expect_map({"type", "center", "amplitude", "omega", "elbow"});
    auto& t = T.tip;
    t.center = r.get_pair("center");
    t.amplitude = r.get_pair("amplitude", t.amplitude);
    t.omega = non_negative(r, "omega", t.omega);
    const std::string elbow = r.get_string("elbow", "down");
    if (elbow != "up" && elbow != "down") r.child("elbow").fail(fmt::format("must be 'up' or 'down', got '{}'", elbow));
    t.elbow_up = elbow == "up";
  } else if (T.type == "joint_move") {
    r.expect_map({"type", "from_deg", "to_deg", "t_start", "duration"});
    auto& t = T.joint_move;
    t.from_deg = r.get_pair("from_deg", t.from_deg);
    t.to_deg = r.get_pair("to_deg", t.to_deg);
    t.t_start = non_negative(r, "t_start", t.t_start);
    t.duration = non_negative(r, "duration", t.duration);
    for (const char* key : {"from_deg", "to_deg"}) {
      const auto& v = key[0] == 'f' ? t.from_deg : t.to_deg;
      for (size_t i = 0; i < 2; ++i)
        if (std::abs(v[i]) > p.plant.joint_limits_deg[i])
          r.child(key).fail(fmt::format("joint {} at {} deg is beyond its limit of {} deg", i + 1, v[i], p.plant.joint_limits_deg[i]));
    }
  } else if (T.type == "tip_move") {
    r.expect_map({"type", "from", "to", "t_start", "duration", "elbow"});
    auto& t = T.tip_move;
    t.from = r.get_pair("from");
    t.to = r.get_pair("to");
    t.t_start = non_negative(r, "t_start", t.t_start);
    t.duration = non_negative(r, "duration", t.duration);
    const std::string elbow = r.get_string("elbow", "down");
    if (elbow != "up" && elbow != "down") r.child("elbow").fail(fmt::format("must be 'up' or 'down', got '{}'", elbow));
    t.elbow_up = elbow == "up";
  } else {
    r.child("type").fail(fmt::format("must be sine, tip_sine, joint_move or tip_move, got '{}'", T.type));
  }
}



void read_controllers(const YamlReader& r, Problem& p) {
  std::vector<std::string> names;
  for (const auto& k : controller_kinds()) names.push_back(k.name);
  r.expect_map(names);
  for (const auto& k : controller_kinds())
    if (r.has(k.name)) {
      k.read(r.child(k.name), p);
      p.controllers.given.insert(k.name);
    }
}

void read_sensors(const YamlReader& r, Problem& p) {
  r.expect_map({"estimator", "encoders", "strain", "tip", "torque_noise", "state_noise_fraction", "log"});
  auto& s = p.sensors;
  s.estimator = r.get_string("estimator", s.estimator);
  if (s.estimator != "kalman" && s.estimator != "ideal")
    r.child("estimator").fail(fmt::format("must be 'kalman' or 'ideal', got '{}'", s.estimator));
  auto sensor = [&](const char* key, bool& on, double& noise, double& resolution) {
    on = r.has(key);
    if (!on) return;
    const YamlReader k = r.child(key);
    if (k.node().IsNull()) return;
    k.expect_map({"noise", "resolution"});
    noise = non_negative(k, "noise", noise);
    resolution = non_negative(k, "resolution", resolution);
  };
  sensor("encoders", s.encoders, s.encoder_noise, s.encoder_resolution);
  sensor("strain", s.strain, s.strain_noise, s.strain_resolution);
  sensor("tip", s.tip, s.tip_noise, s.tip_resolution);
  if (!s.ideal() && !s.encoders && !s.strain && !s.tip) r.fail("the kalman estimator needs at least one sensor (encoders, strain, tip)");
  const bool any = s.encoders || s.strain || s.tip;
  s.log = r.get_bool("log", any);
  if (s.log && !any) r.child("log").fail("true needs a sensor to log (encoders, strain, tip)");
  s.torque_noise = pair_with(r, "torque_noise", s.torque_noise, false);
  s.state_noise_fraction = non_negative(r, "state_noise_fraction", s.state_noise_fraction);
}

void read_excitation(const YamlReader& r, Problem& p) {
  r.expect_map({"type", "on", "amplitude", "t_start", "duration", "band_hz", "clock_period", "order", "period"});
  auto& e = p.excitation;
  const std::string type = r.get_string("type", "");
  if (!parse_excitation_type(type, e.type) || e.type == ExcitationType::kNone)
    r.child("type").fail(fmt::format("must be prbs, chirp or multisine, got '{}'", type));
  const std::string on = r.get_string("on", "torque");
  if (!parse_excitation_target(on, e.on)) r.child("on").fail(fmt::format("must be torque or reference, got '{}'", on));
  e.amplitude = r.get_pair("amplitude");
  e.t_start = non_negative(r, "t_start", e.t_start);
  e.duration = non_negative(r, "duration", e.duration);
  e.band_hz = r.get_pair("band_hz", e.band_hz);
  e.clock_period = non_negative(r, "clock_period", e.clock_period);
  const long order = r.get_integer("order", e.order);
  if (order < ExcitationSpec::kMinOrder || order > ExcitationSpec::kMaxOrder)
    r.child("order").fail(fmt::format("must be from {} to {}, got {}", ExcitationSpec::kMinOrder, ExcitationSpec::kMaxOrder, order));
  e.order = static_cast<int>(order);
  e.period = non_negative(r, "period", e.period);
  e.seed = p.seed;
  if (const auto why = e.invalid_reason(p.simulation.control_period, p.simulation.t_end); !why.empty()) {
    const std::string key = why.substr(0, why.find(':'));
    (r.has(key) ? r.child(key) : r).fail(why.substr(why.find(':') + 2));
  }
}

void read_run(const YamlReader& r, Problem& p) {
  r.expect_map({"controllers"});
  const YamlReader list = r.child("controllers");
  list.expect_sequence();
  auto& c = p.controllers;
  c.run.clear();
  for (size_t i = 0; i < list.size(); ++i) {
    const std::string name = list.item(i).as_string();
    if (!c.defines(name))
      list.item(i).fail(fmt::format("'{}' is not a controller defined under 'controllers' (nor 'none')", name));
    if (std::find(c.run.begin(), c.run.end(), name) != c.run.end())
      list.item(i).fail(fmt::format("'{}' is listed twice (each controller writes one <name>.csv)", name));
    c.run.push_back(name);
  }
  if (c.run.empty()) list.fail("must name at least one controller");
}

void read_initial(const YamlReader& r, Problem& p) {
  r.expect_map({"q", "qdot"});
  const long nq = 2 + p.plant.links[0].modes + p.plant.links[1].modes;
  if (r.has("q")) p.q0 = r.get_doubles("q", nq);
  if (r.has("qdot")) p.qdot0 = r.get_doubles("qdot", nq);
  try {
    check_initial_configuration(p);
  } catch (const InputError& e) {
    r.child("q").fail(e.what());
  }
}

void read_lqr(const YamlReader& r, Problem& p) {
  r.expect_map({"Q", "R"});
  const long nq = 2 + p.plant.links[0].modes + p.plant.links[1].modes;
  p.lqr_Q = read_weight(r, "Q", 2 * nq, false);
  p.lqr_R = read_weight(r, "R", 2, true);
}


}  // namespace

ActorCriticOptions rl_options(const RlSpec& l, std::uint64_t seed) {
  ActorCriticOptions o;
  o.period = l.period;
  o.inversion = l.inversion == "rigid" ? Inversion::kRigid : Inversion::kJointRows;
  o.converge_tol = l.converge_tol;
  o.Q = Eigen::Map<const Vec>(l.Q.data(), 4);
  o.R = Eigen::Map<const Vec>(l.R.data(), 2);
  o.discount_rate = l.discount_rate;
  o.evaluation = l.evaluation;
  o.window = static_cast<int>(l.window);
  o.gradient_gain = l.gradient_gain;
  o.K0 = Mat::Zero(2, 4);
  o.K0(0, 0) = l.K0_kp[0];
  o.K0(1, 1) = l.K0_kp[1];
  o.K0(0, 2) = l.K0_kd[0];
  o.K0(1, 3) = l.K0_kd[1];
  o.probing_std = l.probing_std;
  o.max_iterations = static_cast<int>(l.max_iterations);
  o.seed = seed;
  return o;
}

void check_initial_configuration(const Problem& p) {
  for (size_t i = 0; i < 2 && i < p.q0.size(); ++i) {
    const double limit = p.plant.joint_limits_deg[i] * std::numbers::pi / 180.0;
    if (!(std::abs(p.q0[i]) <= limit))
      throw InputError(fmt::format("the initial angle of joint {} is {} rad ({:.4g} deg), outside its limit of +-{} deg "
                                   "(plant.joint_limits_deg; angles are in radians)",
                                   i + 1, p.q0[i], p.q0[i] * 180.0 / std::numbers::pi, p.plant.joint_limits_deg[i]));
  }
}

Vec configuration_option(const std::string& option, const std::vector<double>& q, int nq, bool joints_alone,
                         const Problem* problem) {
  Vec v = Vec::Zero(nq);
  if (q.empty()) return v;
  if (static_cast<int>(q.size()) != nq && !(joints_alone && q.size() == 2))
    throw OptionError(option, fmt::format(" has {} values, the model has nq = {} (joint angles, then link deflections{})",
                                          q.size(), nq, joints_alone ? "; or the 2 joint angles alone" : ""));
  for (size_t i = 0; i < q.size(); ++i)
    if (!std::isfinite(q[i])) throw OptionError(option, fmt::format(": value {} is {}; give finite numbers", i + 1, q[i]));
  v.head(static_cast<Eigen::Index>(q.size())) = Eigen::Map<const Vec>(q.data(), static_cast<Eigen::Index>(q.size()));
  if (problem) {
    Problem at = *problem;
    at.q0.assign(v.data(), v.data() + nq);
    try {
      check_initial_configuration(at);
    } catch (const InputError& e) {
      throw OptionError(option, fmt::format(": {}", e.what()));
    }
  }
  return v;
}

bool ControllersSpec::defines(const std::string& name) const { return name == "none" || given.count(name) > 0; }

std::vector<std::string> ControllersSpec::defined() const {
  std::vector<std::string> out;
  for (const auto& k : controller_kinds())
    if (given.count(k.name)) out.push_back(k.name);
  return out;
}

namespace {
Problem load_problem_from(const YamlReader& root, const std::string& path);
}  // namespace

Problem load_problem(const std::string& path) { return load_problem_from(YamlReader::load_file(path), path); }

Problem load_problem_text(const std::string& text, const std::string& source) {
  return load_problem_from(YamlReader::load_text(text, source), source);
}

namespace {
Problem load_problem_from(const YamlReader& root, const std::string& path) {
  root.expect_map({"name", "seed", "plant", "controller_model", "payload_schedule", "simulation", "trajectory", "controllers", "run",
                   "initial_state", "metrics", "lqr", "sensors", "excitation"});
  Problem p;
  p.source = path;
  p.name = root.get_string("name", std::filesystem::path(path).stem().string());
  const long seed = root.get_integer("seed", 1);
  if (seed < 0) root.child("seed").fail(fmt::format("must be >= 0, got {}", seed));
  p.seed = static_cast<std::uint64_t>(seed);
  read_plant(root.child("plant"), p);
  if (root.has("controller_model")) read_controller_model(root.child("controller_model"), p);
  if (root.has("payload_schedule")) read_schedule(root.child("payload_schedule"), p);
  if (root.has("simulation")) read_simulation(root.child("simulation"), p);
  p.trajectory.tip.l1 = p.trajectory.tip_move.l1 = p.plant.links[0].length;
  p.trajectory.tip.l2 = p.trajectory.tip_move.l2 = p.plant.links[1].length;
  if (root.has("trajectory")) read_trajectory(root.child("trajectory"), p);
  if (root.has("controllers")) read_controllers(root.child("controllers"), p);
  if (root.has("sensors")) read_sensors(root.child("sensors"), p);
  if (root.has("excitation")) {
    read_excitation(root.child("excitation"), p);
    // A log meant for identification holds the torque between its rows: at the control period unless
    // the file says otherwise.
    if (!(root.has("simulation") && root.child("simulation").has("output_period")))
      p.simulation.output_period = p.simulation.control_period;
  }
  if (root.has("run")) {
    read_run(root.child("run"), p);
  } else {
    auto& c = p.controllers;
    c.run = c.defined();
    if (c.run.empty()) c.run.emplace_back("none");
  }
  if (root.has("metrics")) {
    const YamlReader m = root.child("metrics");
    m.expect_map({"settling_band_rad"});
    p.settling_band_rad = positive(m, "settling_band_rad", p.settling_band_rad);
  }
  if (p.trajectory.type == "tip_sine") {
    const std::string why =
        p.trajectory.tip.check(p.simulation.t_end, p.simulation.control_period, p.plant.joint_limits_deg);
    if (!why.empty()) root.child("trajectory").fail(why);
  }
  if (p.trajectory.type == "tip_move") {
    const std::string why = p.trajectory.tip_move.check(p.simulation.control_period, p.plant.joint_limits_deg);
    if (!why.empty()) root.child("trajectory").fail(why);
  }
  if (const auto move = p.reference()->move(); move && move->t_start + move->duration >= p.simulation.t_end)
    root.child("trajectory").fail(fmt::format("the move ends at t_start + duration = {} s, at or after simulation.t_end = {} s: "
                                              "nothing would show how it settles",
                                              move->t_start + move->duration, p.simulation.t_end));
  if (root.has("initial_state")) read_initial(root.child("initial_state"), p);
  if (root.has("lqr")) read_lqr(root.child("lqr"), p);
  return p;
}

YAML::Node plant_node(const ArmParams& a) {
  YAML::Node plant;
  for (size_t i = 0; i < 2; ++i) {
    const auto& l = a.links[i];
    YAML::Node ln;
    ln["length"] = l.length;
    ln["mass_per_length"] = l.mass_per_length;
    ln["EI"] = l.EI;
    ln["modes"] = l.modes;
    plant["links"].push_back(ln);
    YAML::Node h;
    h["mass"] = a.hubs[i].mass;
    h["inertia"] = a.hubs[i].inertia;
    h["stator_inertia"] = a.hubs[i].stator_inertia;
    plant["hubs"].push_back(h);
  }
  plant["payload"]["mass"] = a.payload.mass;
  plant["payload"]["inertia"] = a.payload.inertia;
  plant["damping"]["modal_zeta"] = a.damping.modal_zeta;
  plant["damping"]["joint_viscous"] = seq(a.damping.joint_viscous);
  plant["actuators"]["gear_ratio"] = seq(a.actuators.gear_ratio);
  plant["actuators"]["torque_constant"] = seq(a.actuators.torque_constant);
  plant["actuators"]["max_current"] = seq(a.actuators.max_current);
  plant["actuators"]["efficiency"] = a.actuators.efficiency;
  plant["joint_limits_deg"] = seq(a.joint_limits_deg);
  plant["inertia_expansion"] = to_string(a.inertia_expansion);
  return plant;
}

}  // namespace

/// Every number of the tree in its shortest form that reads back to the same double (0.119, not the
/// 17 digits 0.11899999999999999 yaml-cpp writes); strings (the name) are left as they are.
void shortest_numbers(YAML::Node node) {
  if (node.IsMap()) {
    for (auto it = node.begin(); it != node.end(); ++it)
      if (it->first.as<std::string>() != "name") shortest_numbers(it->second);
  } else if (node.IsSequence()) {
    for (auto it = node.begin(); it != node.end(); ++it) shortest_numbers(*it);
  } else if (node.IsScalar()) {
    const std::string& text = node.Scalar();
    if (text.find_first_of(".eE") == std::string::npos) return;  // integers and words stay
    char* end = nullptr;
    const double v = std::strtod(text.c_str(), &end);
    if (end != text.c_str() + text.size() || !std::isfinite(v)) return;
    node = fmt::format("{}", v);
  }
}

std::string to_yaml(const Problem& p) {
  YAML::Node root;
  root["name"] = p.name;
  root["seed"] = p.seed;
  root["plant"] = plant_node(p.plant);
  if (p.controller_model) root["controller_model"] = plant_node(*p.controller_model);
  YAML::Node sched(YAML::NodeType::Sequence);
  for (const auto& s : p.payload_schedule) {
    YAML::Node n;
    n["t"] = s.t;
    n["mass"] = s.payload.mass;
    n["inertia"] = s.payload.inertia;
    n.SetStyle(YAML::EmitterStyle::Flow);
    sched.push_back(n);
  }
  root["payload_schedule"] = sched;
  const auto& s = p.simulation;
  root["simulation"]["t_end"] = s.t_end;
  root["simulation"]["control_period"] = s.control_period;
  root["simulation"]["rtol"] = s.rtol;
  root["simulation"]["atol"] = s.atol;
  root["simulation"]["output_period"] = s.output_period;
  root["simulation"]["jacobian"] = s.analytic_jacobian ? "analytic" : "difference_quotient";
  root["simulation"]["method"] = s.method;
  root["simulation"]["nonlinear_solver"] = s.nonlinear_solver;
  root["simulation"]["warm_restart"] = s.warm_restart;
  root["simulation"]["saturate"] = s.saturate;
  root["simulation"]["reinit_torque_jump"] = s.reinit_torque_jump;
  root["simulation"]["max_steps"] = s.max_steps;
  const auto& T = p.trajectory;
  root["trajectory"]["type"] = T.type;
  if (T.type == "sine") {
    root["trajectory"]["amplitude_deg"] = seq(T.sine.amplitude_deg);
    root["trajectory"]["omega"] = seq(T.sine.omega);
    root["trajectory"]["offset_deg"] = seq(T.sine.offset_deg);
  } else if (T.type == "tip_sine") {
    root["trajectory"]["center"] = seq(T.tip.center);
    root["trajectory"]["amplitude"] = seq(T.tip.amplitude);
    root["trajectory"]["omega"] = T.tip.omega;
    root["trajectory"]["elbow"] = T.tip.elbow_up ? "up" : "down";
  } else if (T.type == "joint_move") {
    root["trajectory"]["from_deg"] = seq(T.joint_move.from_deg);
    root["trajectory"]["to_deg"] = seq(T.joint_move.to_deg);
    root["trajectory"]["t_start"] = T.joint_move.t_start;
    root["trajectory"]["duration"] = T.joint_move.duration;
  } else {
    root["trajectory"]["from"] = seq(T.tip_move.from);
    root["trajectory"]["to"] = seq(T.tip_move.to);
    root["trajectory"]["t_start"] = T.tip_move.t_start;
    root["trajectory"]["duration"] = T.tip_move.duration;
    root["trajectory"]["elbow"] = T.tip_move.elbow_up ? "up" : "down";
  }
  YAML::Node ctrl(YAML::NodeType::Map);
  for (const auto& k : controller_kinds())
    if (p.controllers.given.count(k.name)) ctrl[k.name] = k.write(p);
  root["controllers"] = ctrl;
  {
    const auto& ss = p.sensors;
    YAML::Node sn;
    sn["estimator"] = ss.estimator;
    auto sensor = [&](bool on, const char* key, double noise, double resolution) {
      if (!on) return;
      sn[key]["noise"] = noise;
      sn[key]["resolution"] = resolution;
    };
    sensor(ss.encoders, "encoders", ss.encoder_noise, ss.encoder_resolution);
    sensor(ss.strain, "strain", ss.strain_noise, ss.strain_resolution);
    sensor(ss.tip, "tip", ss.tip_noise, ss.tip_resolution);
    sn["log"] = ss.log;
    sn["torque_noise"] = seq(ss.torque_noise);
    sn["state_noise_fraction"] = ss.state_noise_fraction;
    root["sensors"] = sn;
  }
  if (p.excitation.active()) {
    const auto& e = p.excitation;
    YAML::Node x;
    x["type"] = to_string(e.type);
    x["on"] = to_string(e.on);
    x["amplitude"] = seq(e.amplitude);
    x["t_start"] = e.t_start;
    x["duration"] = e.duration;
    if (e.type == ExcitationType::kPrbs) {
      x["clock_period"] = e.clock_period;
      x["order"] = e.order;
    } else {
      x["band_hz"] = seq(e.band_hz);
    }
    if (e.type == ExcitationType::kMultisine) x["period"] = e.period;
    root["excitation"] = x;
  }
  root["run"]["controllers"] = seq(p.controllers.run);
  root["metrics"]["settling_band_rad"] = p.settling_band_rad;
  if (!p.q0.empty()) root["initial_state"]["q"] = seq(p.q0);
  if (!p.qdot0.empty()) root["initial_state"]["qdot"] = seq(p.qdot0);
  if (p.lqr_Q.size()) {
    root["lqr"]["Q"] = rows(p.lqr_Q);
    root["lqr"]["R"] = rows(p.lqr_R);
  }
  shortest_numbers(root);
  YAML::Emitter out;
  out.SetDoublePrecision(17);
  out << root;
  std::string text = fmt::format("# Fully resolved problem (every default filled in), read from {}\n", printable(p.source));
  for (size_t i = 0; i < 2; ++i) {
    const auto& sec = p.sections[i];
    if (sec.given)
      text += fmt::format("# links[{}]: EI and mass_per_length derived from E = {}, density = {}, section {} x {}\n", i,
                          sec.E, sec.density, sec.width, sec.thickness);
  }
  return text + out.c_str() + "\n";
}

std::shared_ptr<const ReferenceTrajectory> Problem::reference() const {
  if (trajectory.type == "tip_sine") return std::make_shared<TipSineTrajectory>(trajectory.tip);
  if (trajectory.type == "joint_move") return std::make_shared<JointMoveTrajectory>(trajectory.joint_move);
  if (trajectory.type == "tip_move") return std::make_shared<TipMoveTrajectory>(trajectory.tip_move);
  return std::make_shared<SineTrajectory>(trajectory.sine);
}

std::string default_problem_path(const std::string& argv0) {
  namespace fs = std::filesystem;
  std::vector<fs::path> candidates;
  if (const char* env = std::getenv("FLEXARM_PROBLEMS")) candidates.emplace_back(fs::path(env) / "paper.yaml");
  candidates.emplace_back(fs::path("problems") / "paper.yaml");
  std::error_code ec;
  fs::path exe = fs::canonical(fs::path(argv0), ec);
  if (!ec) {
    for (fs::path d = exe.parent_path(); !d.empty() && d != d.root_path(); d = d.parent_path())
      candidates.push_back(d / "problems" / "paper.yaml");
  }
  for (const auto& c : candidates)
    if (fs::exists(c)) return c.string();
  throw InputError("no problem file given and problems/paper.yaml not found (run from the project folder or set "
                   "FLEXARM_PROBLEMS)");
}

}  // namespace flexarm
