#include "flexarm/io/problem.hpp"

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <sstream>

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include "flexarm/core/error.hpp"
#include "yaml_reader.hpp"

namespace flexarm {
namespace {

using io::YamlReader;

double positive(const YamlReader& r, const std::string& key, std::optional<double> fallback = std::nullopt) {
  const double v = r.get_double(key, fallback);
  if (!(v > 0.0)) r.child(key).fail(fmt::format("must be positive, got {}", v));
  return v;
}
double non_negative(const YamlReader& r, const std::string& key, std::optional<double> fallback = std::nullopt) {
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

void read_link(const YamlReader& r, LinkParams& link, LinkSectionSpec& sec) {
  r.expect_map({"length", "mass_per_length", "EI", "modes", "E", "density", "section"});
  link.length = positive(r, "length");
  const long modes = r.get_integer("modes", 2);
  if (modes < 1 || modes > 4) r.child("modes").fail(fmt::format("must be an integer from 1 to 4, got {}", modes));
  link.modes = static_cast<int>(modes);
  const bool direct = r.has("EI") || r.has("mass_per_length");
  const bool material = r.has("E") || r.has("density") || r.has("section");
  if (direct && material)
    r.fail("give either EI and mass_per_length, or E, density and section, not both");
  if (material) {
    sec.given = true;
    sec.E = positive(r, "E");
    sec.density = positive(r, "density");
    const YamlReader s = r.child("section");
    s.expect_map({"width", "thickness"});
    sec.width = positive(s, "width");
    sec.thickness = positive(s, "thickness");
    // Bending in the plane of motion: the thin dimension (thickness) lies in that plane.
    link.EI = sec.E * sec.width * std::pow(sec.thickness, 3) / 12.0;
    link.mass_per_length = sec.density * sec.width * sec.thickness;
  } else {
    link.EI = positive(r, "EI");
    link.mass_per_length = positive(r, "mass_per_length");
  }
}

void read_plant(const YamlReader& r, Problem& p) {
  r.expect_map({"links", "hubs", "payload", "damping", "actuators", "joint_limits_deg"});
  auto& a = p.plant;
  const YamlReader links = r.child("links");
  links.expect_sequence(2);
  for (size_t i = 0; i < 2; ++i) read_link(links.item(i), a.links[i], p.sections[i]);
  if (r.has("hubs")) {
    const YamlReader hubs = r.child("hubs");
    hubs.expect_sequence(2);
    for (size_t i = 0; i < 2; ++i) {
      const YamlReader h = hubs.item(i);
      h.expect_map({"mass", "inertia"});
      a.hubs[i].mass = non_negative(h, "mass", a.hubs[i].mass);
      a.hubs[i].inertia = non_negative(h, "inertia", a.hubs[i].inertia);
    }
  }
  if (r.has("payload")) {
    const YamlReader pl = r.child("payload");
    pl.expect_map({"mass", "inertia"});
    a.payload.mass = non_negative(pl, "mass", a.payload.mass);
    a.payload.inertia = non_negative(pl, "inertia", a.payload.inertia);
  }
  if (r.has("damping")) {
    const YamlReader d = r.child("damping");
    d.expect_map({"modal_zeta", "joint_viscous"});
    a.damping.modal_zeta = non_negative(d, "modal_zeta", a.damping.modal_zeta);
    if (a.damping.modal_zeta >= 1.0)
      d.child("modal_zeta").fail(fmt::format("must be < 1 (an underdamped structure), got {}", a.damping.modal_zeta));
    a.damping.joint_viscous = pair_with(d, "joint_viscous", a.damping.joint_viscous, false);
  }
  if (r.has("actuators")) {
    const YamlReader act = r.child("actuators");
    act.expect_map({"gear_ratio", "torque_constant", "max_current", "efficiency"});
    a.actuators.gear_ratio = pair_with(act, "gear_ratio", a.actuators.gear_ratio, true);
    a.actuators.torque_constant = pair_with(act, "torque_constant", a.actuators.torque_constant, true);
    a.actuators.max_current = pair_with(act, "max_current", a.actuators.max_current, true);
    a.actuators.efficiency = positive(act, "efficiency", a.actuators.efficiency);
    if (a.actuators.efficiency > 1.0)
      act.child("efficiency").fail(fmt::format("must be in (0, 1], got {}", a.actuators.efficiency));
  }
  a.joint_limits_deg = pair_with(r, "joint_limits_deg", a.joint_limits_deg, true);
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
    step.payload.mass = non_negative(s, "mass");
    // Default inertia: the nominal payload's, scaled with the mass (a body of the same shape).
    const double nominal_ratio = p.plant.payload.mass > 0 ? p.plant.payload.inertia / p.plant.payload.mass : 0.0;
    step.payload.inertia = non_negative(s, "inertia", nominal_ratio * step.payload.mass);
    p.payload_schedule.push_back(step);
  }
}

void read_simulation(const YamlReader& r, Problem& p) {
  r.expect_map({"t_end", "control_period", "rtol", "atol", "output_period", "jacobian", "saturate",
                "reinit_torque_jump", "max_steps", "method", "warm_restart"});
  auto& s = p.simulation;
  s.t_end = positive(r, "t_end", s.t_end);
  s.control_period = positive(r, "control_period", s.control_period);
  s.rtol = positive(r, "rtol", s.rtol);
  if (s.rtol >= 1.0) r.child("rtol").fail(fmt::format("must be < 1, got {}", s.rtol));
  s.atol = positive(r, "atol", s.atol);
  s.output_period = positive(r, "output_period", s.output_period);
  if (s.control_period > s.t_end)
    r.child("control_period").fail(fmt::format("must not exceed t_end = {}, got {}", s.t_end, s.control_period));
  const std::string jac = r.get_string("jacobian", "analytic");
  if (jac != "analytic" && jac != "difference_quotient")
    r.child("jacobian").fail(fmt::format("must be 'analytic' or 'difference_quotient', got '{}'", jac));
  s.analytic_jacobian = jac == "analytic";
  s.method = r.get_string("method", s.method);
  if (s.method != "bdf" && s.method != "adams")
    r.child("method").fail(fmt::format("must be 'bdf' or 'adams', got '{}'", s.method));
  s.warm_restart = r.get_bool("warm_restart", s.warm_restart);
  s.saturate = r.get_bool("saturate", s.saturate);
  s.reinit_torque_jump = non_negative(r, "reinit_torque_jump", s.reinit_torque_jump);
  s.max_steps = r.get_integer("max_steps", s.max_steps);
  if (s.max_steps < 1) r.child("max_steps").fail(fmt::format("must be >= 1, got {}", s.max_steps));
}

void read_trajectory(const YamlReader& r, Problem& p) {
  r.expect_map({"type", "amplitude_deg", "omega", "offset_deg"});
  const std::string type = r.get_string("type", "sine");
  if (type != "sine") r.child("type").fail(fmt::format("must be 'sine', got '{}'", type));
  auto& t = p.trajectory;
  t.amplitude_deg = pair_with(r, "amplitude_deg", t.amplitude_deg, false);
  t.omega = pair_with(r, "omega", t.omega, false);
  t.offset_deg = r.get_pair("offset_deg", t.offset_deg);
  for (size_t i = 0; i < 2; ++i) {
    const double peak = std::abs(t.offset_deg[i]) + t.amplitude_deg[i];
    if (peak > p.plant.joint_limits_deg[i])
      r.child("amplitude_deg").fail(fmt::format("joint {} would reach {} deg, beyond its limit of {} deg", i + 1, peak,
                                                p.plant.joint_limits_deg[i]));
  }
}

void read_controller(const YamlReader& r, Problem& p) {
  r.expect_map({"type", "kp", "kd"});
  auto& c = p.controller;
  c.type = r.get_string("type", c.type);
  if (c.type != "pd" && c.type != "none") r.child("type").fail(fmt::format("must be 'pd' or 'none', got '{}'", c.type));
  c.kp = pair_with(r, "kp", c.kp, false);
  c.kd = pair_with(r, "kd", c.kd, false);
}

void read_initial(const YamlReader& r, Problem& p) {
  r.expect_map({"q", "qdot"});
  const long nq = 2 + p.plant.links[0].modes + p.plant.links[1].modes;
  if (r.has("q")) p.q0 = r.get_doubles("q", nq);
  if (r.has("qdot")) p.qdot0 = r.get_doubles("qdot", nq);
}

template <typename T>
YAML::Node seq(const T& v) {
  YAML::Node n(YAML::NodeType::Sequence);
  for (const auto& x : v) n.push_back(x);
  n.SetStyle(YAML::EmitterStyle::Flow);
  return n;
}

}  // namespace

Problem load_problem(const std::string& path) {
  const YamlReader root = YamlReader::load_file(path);
  root.expect_map({"name", "seed", "plant", "payload_schedule", "simulation", "trajectory", "controller",
                   "initial_state"});
  Problem p;
  p.source = path;
  p.name = root.get_string("name", std::filesystem::path(path).stem().string());
  const long seed = root.get_integer("seed", 1);
  if (seed < 0) root.child("seed").fail(fmt::format("must be >= 0, got {}", seed));
  p.seed = static_cast<std::uint64_t>(seed);
  read_plant(root.child("plant"), p);
  if (root.has("payload_schedule")) read_schedule(root.child("payload_schedule"), p);
  if (root.has("simulation")) read_simulation(root.child("simulation"), p);
  if (root.has("trajectory")) read_trajectory(root.child("trajectory"), p);
  if (root.has("controller")) read_controller(root.child("controller"), p);
  if (root.has("initial_state")) read_initial(root.child("initial_state"), p);
  return p;
}

std::string to_yaml(const Problem& p) {
  YAML::Node root;
  root["name"] = p.name;
  root["seed"] = p.seed;
  YAML::Node plant;
  for (size_t i = 0; i < 2; ++i) {
    const auto& l = p.plant.links[i];
    YAML::Node ln;
    ln["length"] = l.length;
    ln["mass_per_length"] = l.mass_per_length;
    ln["EI"] = l.EI;
    ln["modes"] = l.modes;
    plant["links"].push_back(ln);
    YAML::Node h;
    h["mass"] = p.plant.hubs[i].mass;
    h["inertia"] = p.plant.hubs[i].inertia;
    plant["hubs"].push_back(h);
  }
  plant["payload"]["mass"] = p.plant.payload.mass;
  plant["payload"]["inertia"] = p.plant.payload.inertia;
  plant["damping"]["modal_zeta"] = p.plant.damping.modal_zeta;
  plant["damping"]["joint_viscous"] = seq(p.plant.damping.joint_viscous);
  plant["actuators"]["gear_ratio"] = seq(p.plant.actuators.gear_ratio);
  plant["actuators"]["torque_constant"] = seq(p.plant.actuators.torque_constant);
  plant["actuators"]["max_current"] = seq(p.plant.actuators.max_current);
  plant["actuators"]["efficiency"] = p.plant.actuators.efficiency;
  plant["joint_limits_deg"] = seq(p.plant.joint_limits_deg);
  root["plant"] = plant;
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
  root["simulation"]["warm_restart"] = s.warm_restart;
  root["simulation"]["saturate"] = s.saturate;
  root["simulation"]["reinit_torque_jump"] = s.reinit_torque_jump;
  root["simulation"]["max_steps"] = s.max_steps;
  root["trajectory"]["type"] = "sine";
  root["trajectory"]["amplitude_deg"] = seq(p.trajectory.amplitude_deg);
  root["trajectory"]["omega"] = seq(p.trajectory.omega);
  root["trajectory"]["offset_deg"] = seq(p.trajectory.offset_deg);
  root["controller"]["type"] = p.controller.type;
  root["controller"]["kp"] = seq(p.controller.kp);
  root["controller"]["kd"] = seq(p.controller.kd);
  if (!p.q0.empty()) root["initial_state"]["q"] = seq(p.q0);
  if (!p.qdot0.empty()) root["initial_state"]["qdot"] = seq(p.qdot0);
  YAML::Emitter out;
  out.SetDoublePrecision(17);
  out << root;
  std::string text = fmt::format("# Fully resolved problem (every default filled in), read from {}\n", p.source);
  for (size_t i = 0; i < 2; ++i) {
    const auto& sec = p.sections[i];
    if (sec.given)
      text += fmt::format("# links[{}]: EI and mass_per_length derived from E = {}, density = {}, section {} x {}\n", i,
                          sec.E, sec.density, sec.width, sec.thickness);
  }
  return text + out.c_str() + "\n";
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
