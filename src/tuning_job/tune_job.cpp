#include "flexarm/tuning_job/tune_job.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <random>
#include <set>
#include <sstream>

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include "flexarm/core/error.hpp"
#include "flexarm/schema/controller_registry.hpp"
#include "flexarm/schema/problem_keys.hpp"
#include "flexarm/tuning_job/run_terms.hpp"
#include "flexarm/io/yaml_reader.hpp"

namespace flexarm {
namespace {

using io::YamlReader;

std::string emit(const YAML::Node& n, bool flow) {
  YAML::Emitter out;
  out.SetDoublePrecision(17);
  if (flow) out << YAML::Flow;
  out << n;
  return out.c_str();
}

/// Merges `src` over `dst`: maps key by key, anything else replaces — and a map whose `type` differs
/// (a trajectory of another kind) replaces too, as its keys are another object's.
void merge_into(YAML::Node dst, const YAML::Node& src) {
  auto same_type = [](const YAML::Node& a, const YAML::Node& b) {
    return !b["type"] || !a["type"] || a["type"].as<std::string>() == b["type"].as<std::string>();
  };
  for (auto it = src.begin(); it != src.end(); ++it) {
    const std::string k = it->first.as<std::string>();
    if (it->second.IsMap() && dst[k] && dst[k].IsMap() && same_type(dst[k], it->second)) {
      merge_into(dst[k], it->second);
    } else {
      dst[k] = YAML::Clone(it->second);
    }
  }
}

/// Runs `f`, turning an InputError into one located at `where`.
template <class F>
auto located(const YamlReader& where, const std::string& what, F&& f) -> decltype(f()) {
  try {
    return f();
  } catch (const InputError& e) {
    where.fail(what.empty() ? e.what() : what + ": " + e.what());
  }
}

std::vector<std::pair<std::string, double>> read_set(const YamlReader& r) {
  if (!r.is_map()) r.fail("must be a map of key paths to numbers");
  std::vector<std::pair<std::string, double>> out;
  for (auto it = r.node().begin(); it != r.node().end(); ++it) {
    const std::string key = it->first.as<std::string>();
    out.emplace_back(key, r.child(key).as_double());
  }
  return out;
}

void read_variables(const YamlReader& vr, TuneJob& job) {
  vr.expect_sequence();
  if (vr.size() == 0) vr.fail("needs at least one variable");
  std::set<std::string> seen;
  for (size_t i = 0; i < vr.size(); ++i) {
    const YamlReader v = vr.item(i);
    v.expect_map({"key", "lower", "upper", "log", "initial"});
    TuneVariable var;
    var.key = v.get_string("key");
    if (!seen.insert(var.key).second) v.child("key").fail(fmt::format("variable '{}' is given twice", var.key));
    const double base_value = located(v.child("key"), "", [&] { return problem_value(job.base, var.key); });
    // The search is continuous: a key the problem reads as an integer (modes, seed, ...) refuses a value
    // between two integers, which is what every evaluation would give it. Only an integral value can be
    // an integer setting's, so the probe (a reload) is skipped for the others.
    if (base_value == std::floor(base_value)) {
      try {
        (void)with_problem_values(job.base, {{var.key, base_value + 0.5}});
      } catch (const InputError& e) {
        if (std::string(e.what()).find("must be a decimal integer") != std::string::npos)
          v.child("key").fail(fmt::format("'{}' is an integer setting; the gain search varies continuous values "
                                          "only (sweep it with a grid of scenarios instead)",
                                          var.key));
      }
    }
    var.lower = v.get_double("lower");
    var.upper = v.get_double("upper");
    var.log = v.get_bool("log", false);
    if (!(var.lower < var.upper))
      v.child("upper").fail(fmt::format("empty bounds: lower {} is not below upper {}", var.lower, var.upper));
    if (var.log && !(var.lower > 0)) v.child("lower").fail(fmt::format("log scaling needs lower > 0, got {}", var.lower));
    var.initial = v.get_double("initial", base_value);
    if (!(var.initial >= var.lower && var.initial <= var.upper))
      (v.has("initial") ? v.child("initial") : v.child("key"))
          .fail(fmt::format("initial value {} is outside the bounds [{}, {}]", var.initial, var.lower, var.upper));
    job.variables.push_back(var);
  }
}

/// uncertainty: {samples, seed, design, parameters: [{key, distribution, ...}]} read into job.uncertainty,
/// and the draws (samples x parameters; empty without the section).
std::vector<std::vector<double>> read_uncertainty(const YamlReader& root, TuneJob& job) {
  if (!root.has("uncertainty")) return {};
  TuneUncertainty& u = job.uncertainty;
  const YamlReader ur = root.child("uncertainty");
  ur.expect_map({"samples", "seed", "design", "parameters"});
  const long n = ur.get_integer("samples");
  if (n < 1 || n > 10000) ur.child("samples").fail(fmt::format("must be in [1, 10000], got {}", n));
  u.samples = static_cast<int>(n);
  const long seed = ur.get_integer("seed", static_cast<long>(job.seed));
  if (seed < 0) ur.child("seed").fail(fmt::format("must be >= 0, got {}", seed));
  u.seed = static_cast<std::uint64_t>(seed);
  const std::string design = ur.get_string("design", "nominal");
  if (design != "nominal" && design != "sampled")
    ur.child("design").fail(fmt::format("must be nominal (designed on the unperturbed plant) or sampled, got '{}'", design));
  u.design_nominal = design == "nominal";
  const YamlReader pr = ur.child("parameters");
  pr.expect_sequence();
  if (pr.size() == 0) pr.fail("needs at least one parameter");
  std::set<std::string> seen;
  for (size_t i = 0; i < pr.size(); ++i) {
    const YamlReader q = pr.item(i);
    q.expect_map({"key", "distribution", "lower", "upper", "mean", "std"});
    TuneUncertainty::Parameter par;
    par.key = q.get_string("key");
    if (!seen.insert(par.key).second) q.child("key").fail(fmt::format("'{}' is given twice", par.key));
    const double base = located(q.child("key"), "", [&] { return problem_value(job.base, par.key); });
    const std::string dist = q.get_string("distribution");
    if (dist == "uniform") {
      par.kind = TuneUncertainty::Parameter::Kind::kUniform;
      par.lower = q.get_double("lower");
      par.upper = q.get_double("upper");
      if (q.has("mean") || q.has("std")) q.fail("a uniform distribution has lower and upper only");
    } else if (dist == "normal") {
      par.kind = TuneUncertainty::Parameter::Kind::kNormal;
      par.mean = q.get_double("mean", base);
      par.std = q.get_double("std");
      if (!(par.std > 0) || !std::isfinite(par.std)) q.child("std").fail(fmt::format("must be > 0, got {}", par.std));
      par.lower = q.get_double("lower", -std::numeric_limits<double>::infinity());
      par.upper = q.get_double("upper", std::numeric_limits<double>::infinity());
    } else {
      q.child("distribution").fail(fmt::format("must be uniform or normal, got '{}'", dist));
    }
    if (!(par.lower < par.upper)) q.fail(fmt::format("empty range: lower {} is not below upper {}", par.lower, par.upper));
    u.parameters.push_back(par);
  }
  // Draws in a fixed order (sample by sample, parameter by parameter) from one seeded generator.
  std::seed_seq sq{static_cast<std::uint32_t>(u.seed), static_cast<std::uint32_t>(u.seed >> 32), 0x75u};
  std::mt19937_64 gen(sq);
  std::vector<std::vector<double>> draws(static_cast<size_t>(u.samples));
  for (auto& d : draws)
    for (size_t j = 0; j < u.parameters.size(); ++j) {
      const auto& par = u.parameters[j];
      double x = 0.0;
      if (par.kind == TuneUncertainty::Parameter::Kind::kUniform) {
        x = std::uniform_real_distribution<double>(par.lower, par.upper)(gen);
      } else {
        std::normal_distribution<double> N(par.mean, par.std);
        int tries = 0;
        do x = N(gen);
        while ((x < par.lower || x > par.upper) && ++tries < 1000);
        if (x < par.lower || x > par.upper)
          pr.item(j).fail(fmt::format("the truncation [{}, {}] holds almost none of N({}, {}^2)", par.lower, par.upper,
                                      par.mean, par.std));
      }
      d.push_back(x);
    }
  return draws;
}

void read_scenarios(const YamlReader& root, TuneJob& job) {
  struct Given {
    std::string name;
    YAML::Node overlay;
    std::vector<std::pair<std::string, double>> set;
    YamlReader where;
  };
  std::vector<Given> given;
  if (root.has("scenarios")) {
    const YamlReader sr = root.child("scenarios");
    sr.expect_sequence();
    if (sr.size() == 0) sr.fail("needs at least one scenario (or leave the key out: one scenario, the problem itself)");
    for (size_t i = 0; i < sr.size(); ++i) {
      const YamlReader s = sr.item(i);
      s.expect_map({"name", "problem", "set"});
      Given g{s.get_string("name"), YAML::Node(YAML::NodeType::Map), {}, s};
      // A name is a table cell, a CSV value and a figure's legend: one line of printable text.
      if (g.name.empty() || std::any_of(g.name.begin(), g.name.end(), [](char c) {
            return static_cast<unsigned char>(c) < 0x20 || c == 0x7F;
          }))
        s.child("name").fail(fmt::format("must be one line of printable text, got '{}'", printable(g.name)));
      if (s.has("problem")) {
        if (!s.child("problem").is_map()) s.child("problem").fail("must be a map (a partial problem)");
        g.overlay = YAML::Clone(s.child("problem").node());
      }
      if (s.has("set")) g.set = read_set(s.child("set"));
      given.push_back(std::move(g));
    }
  } else {
    given.push_back({"nominal", YAML::Node(YAML::NodeType::Map), {}, root});
  }
  // A grid crosses every scenario with every combination of its key paths' values.
  std::vector<std::pair<std::string, std::vector<double>>> grid;
  if (root.has("grid")) {
    const YamlReader gr = root.child("grid");
    if (!gr.is_map() || gr.size() == 0) gr.fail("must be a map of key paths to lists of numbers");
    for (auto it = gr.node().begin(); it != gr.node().end(); ++it) {
      const std::string key = it->first.as<std::string>();
      const YamlReader values = gr.child(key);
      values.expect_sequence();
      if (values.size() == 0) values.fail("needs at least one value");
      std::vector<double> v;
      for (size_t k = 0; k < values.size(); ++k) v.push_back(values.item(k).as_double());
      grid.emplace_back(key, v);
    }
  }
  const std::vector<std::vector<double>> draws = read_uncertainty(root, job);
  const size_t samples = std::max<size_t>(1, draws.size());
  // Every scenario is simulated in every evaluation: their count is bounded like the uncertainty samples.
  constexpr double kMaxScenarios = 10000;
  double count = static_cast<double>(given.size() * samples);
  for (const auto& [k, v] : grid) count *= static_cast<double>(v.size());
  if (count > kMaxScenarios)
    (root.has("grid") ? root.child("grid") : root)
        .fail(fmt::format("{} scenarios x grid combinations x uncertainty samples = {:.0f} scenarios, at most {:.0f} "
                          "(each is simulated in every evaluation)",
                          given.size(), count, kMaxScenarios));
  std::set<std::string> names;
  const std::string base_text = to_yaml(job.base);
  for (const auto& g : given) {
    size_t combos = 1;
    for (const auto& [k, v] : grid) combos *= v.size();
    for (size_t c = 0; c < combos * samples; ++c) {
      const size_t sample = c % samples;
      TuneScenario sc;
      sc.name = g.name;
      YAML::Node overlay = YAML::Clone(g.overlay);
      sc.set = g.set;
      size_t rest = c / samples;
      std::string suffix;
      for (const auto& [k, v] : grid) {
        const double value = v[rest % v.size()];
        rest /= v.size();
        sc.set.emplace_back(k, value);
        suffix += fmt::format("{}{}={}", suffix.empty() ? "" : ",", k, value);
      }
      if (!suffix.empty()) sc.name += "/" + suffix;
      if (!draws.empty()) sc.name += fmt::format("/sample{}", sample + 1);
      if (!names.insert(sc.name).second) g.where.fail(fmt::format("scenario name '{}' is used twice", sc.name));
      const std::string src = fmt::format("{} scenario '{}'", job.source, sc.name);
      auto resolve = [&](const YAML::Node& over) {
        YAML::Node merged = YAML::Load(base_text);
        merge_into(merged, over);
        Problem pr = located(g.where, fmt::format("scenario '{}'", sc.name),
                             [&] { return load_problem_text(emit(merged, false), src); });
        if (!sc.set.empty())
          pr = located(g.where, fmt::format("scenario '{}'", sc.name), [&] { return with_problem_values(pr, sc.set); });
        return pr;
      };
      if (!draws.empty()) {
        // The controller is designed on the scenario's plant before the draw (unless the scenario says).
        if (job.uncertainty.design_nominal && !overlay["controller_model"] && !job.base.controller_model)
          overlay["controller_model"] = YAML::Load(to_yaml(resolve(overlay)))["plant"];
        for (size_t j = 0; j < job.uncertainty.parameters.size(); ++j)
          sc.set.emplace_back(job.uncertainty.parameters[j].key, draws[sample][j]);
      }
      sc.overlay_yaml = emit(overlay, true);
      sc.problem = resolve(overlay);
      for (const auto& var : job.variables)
        located(g.where, fmt::format("scenario '{}'", sc.name), [&] { return problem_value(sc.problem, var.key); });
      job.scenarios.push_back(std::move(sc));
    }
  }
}

void read_objective(const YamlReader& o, TuneJob& job) {
  const YamlReader t = o.child("terms");
  if (!t.is_map() || t.size() == 0) t.fail("must be a map of term names to weights");
  const auto& known = objective_term_names();
  for (auto it = t.node().begin(); it != t.node().end(); ++it) {
    const std::string name = it->first.as<std::string>();
    if (std::find(known.begin(), known.end(), name) == known.end()) {
      std::string list;
      for (const auto& k : known) list += (list.empty() ? "" : ", ") + k;
      t.child(name).fail(fmt::format("unknown objective term '{}' (known: {})", name, list));
    }
    if (is_move_term(name))
      for (const auto& sc : job.scenarios)
        if (!sc.problem.reference()->move())
          t.child(name).fail(fmt::format("'{}' is a step-response term: scenario '{}' tracks a {} reference, not a move "
                                         "(trajectory.type joint_move or tip_move)",
                                         name, sc.name, sc.problem.trajectory.type));
    const double w = t.child(name).as_double();
    if (!(w > 0)) t.child(name).fail(fmt::format("a weight must be > 0, got {}", w));
    job.objective.weights.emplace_back(name, w);
  }
  o.expect_map({"terms", "aggregate", "normalise", "cvar_alpha"});
  const std::string agg = o.get_string("aggregate", "mean");
  using A = TuneObjective::Aggregate;
  if (agg == "mean") {
    job.objective.aggregate = A::kMean;
  } else if (agg == "worst") {
    job.objective.aggregate = A::kWorst;
  } else if (agg == "cvar") {
    job.objective.aggregate = A::kCvar;
  } else {
    o.child("aggregate").fail(fmt::format("must be mean, worst or cvar, got '{}'", agg));
  }
  job.objective.cvar_alpha = o.get_double("cvar_alpha", 0.2);
  if (!(job.objective.cvar_alpha > 0 && job.objective.cvar_alpha <= 1))
    o.child("cvar_alpha").fail(fmt::format("must be in (0, 1], got {}", job.objective.cvar_alpha));
  if (o.has("cvar_alpha") && job.objective.aggregate != A::kCvar)
    o.child("cvar_alpha").fail("belongs to aggregate: cvar");
  const std::string norm = o.get_string("normalise", "start");
  if (norm != "start" && norm != "none") o.child("normalise").fail(fmt::format("must be start or none, got '{}'", norm));
  job.objective.normalise = norm == "start";
}

void read_search(const YamlReader& s, TuneJob& job) {
  s.expect_map({"algorithm", "local_algorithm", "starts", "max_evaluations", "max_time_s", "xtol_rel", "ftol_rel",
                "initial_step"});
  auto& o = job.search;
  o.algorithm = s.get_string("algorithm", "LN_BOBYQA");
  o.local_algorithm = s.get_string("local_algorithm", "LN_BOBYQA");
  const long starts = s.get_integer("starts", 1);
  if (starts < 1 || starts > 100000) s.child("starts").fail(fmt::format("must be in 1..100000, got {}", starts));
  job.starts = static_cast<int>(starts);
  const long me = s.get_integer("max_evaluations", 100);
  if (me < 1 || me > 100000000) s.child("max_evaluations").fail(fmt::format("must be >= 1, got {}", me));
  o.max_evaluations = static_cast<int>(me);
  o.max_time_s = s.get_double("max_time_s", 0.0);
  o.xtol_rel = s.get_double("xtol_rel", 1e-4);
  o.ftol_rel = s.get_double("ftol_rel", 0.0);
  o.initial_step = s.get_double("initial_step", 0.1);
  located(s, "", [&] {
    validate_settings(o);
    return 0;
  });
}

TuneJob load_from(const YamlReader& root, const std::string& source, const std::string& base_dir,
                  const TuneJobOverrides& over) {
  root.expect_map({"name", "seed", "problem", "controller", "variables", "scenarios", "grid", "uncertainty",
                   "objective", "constraints", "search", "compare"});
  TuneJob job;
  job.source = source;
  job.name = root.get_string("name", std::filesystem::path(source).stem().string());
  const long seed = root.get_integer("seed", 1);
  if (seed < 0) root.child("seed").fail(fmt::format("must be >= 0, got {}", seed));
  job.seed = static_cast<std::uint64_t>(seed);

  const YamlReader pr = root.child("problem");
  if (!over.problem.empty()) {
    job.base = load_problem(over.problem);  // tune --problem: the job's own problem is not read
  } else if (pr.node().IsScalar()) {
    const auto path = std::filesystem::path(base_dir) / pr.as_string();
    if (!std::filesystem::is_regular_file(path)) pr.fail(fmt::format("cannot open the problem file '{}'", path.string()));
    job.base = load_problem(path.string());
  } else if (pr.is_map()) {
    job.base = load_problem_text(emit(pr.node(), false), source + " (its problem)");
  } else {
    pr.fail("must be a problem file name (relative to the job) or a problem map");
  }
  job.base = with_problem_settings(job.base, over.set);

  job.controller = root.get_string("controller");
  const auto& c = job.base.controllers;
  const std::string& name = job.controller;
  // rl_modal learns its gain: there is nothing fixed to tune (its cost is controllers.lqr's).
  if (const ControllerKind* kind = find_controller_kind(name); !kind || !kind->tunable)
    root.child("controller").fail(fmt::format("must be one of {}, got '{}'", controller_kind_names(", ", true), name));
  if (!c.defines(name)) root.child("controller").fail(fmt::format("controller '{}' is not defined in the problem", name));

  read_variables(root.child("variables"), job);
  located(root.child("variables"), "the initial values", [&] { return with_problem_values(job.base, job.assignment(job.initial_point())); });
  read_scenarios(root, job);
  read_objective(root.child("objective"), job);
  if (root.has("constraints")) {
    const YamlReader cr = root.child("constraints");
    cr.expect_map({"peak_torque", "joint_range", "stability", "max_growth_rate"});
    job.constraints.max_growth_rate = cr.get_double("max_growth_rate", 0.0);
    job.constraints.peak_torque = cr.get_bool("peak_torque", true);
    job.constraints.joint_range = cr.get_bool("joint_range", true);
    job.constraints.stability = cr.get_bool("stability", true);
  }

  if (root.has("search")) {
    read_search(root.child("search"), job);
  } else {
    job.search.xtol_rel = 1e-4;
    job.search.max_evaluations = 100;
  }
  if (over.max_evaluations > 0) job.search.max_evaluations = over.max_evaluations;
  if (over.max_time_s >= 0) job.search.max_time_s = over.max_time_s;
  job.search.seed = job.seed;
  job.compare = root.get_bool("compare", true);
  return job;
}

}  // namespace

double TuneObjective::combine(std::vector<double> v) const {
  FLEXARM_CHECK(!v.empty(), "combine: no scenario");
  std::sort(v.begin(), v.end(), std::greater<>());
  if (aggregate == Aggregate::kWorst) return v.front();
  const size_t n = aggregate == Aggregate::kCvar
                       ? std::max<size_t>(1, static_cast<size_t>(std::ceil(cvar_alpha * static_cast<double>(v.size()) - 1e-12)))
                       : v.size();
  double s = 0.0;
  for (size_t i = 0; i < n; ++i) s += v[i];
  return s / static_cast<double>(n);
}

std::string TuneObjective::aggregate_name() const {
  return aggregate == Aggregate::kWorst ? "worst" : aggregate == Aggregate::kCvar ? fmt::format("cvar({})", cvar_alpha) : "mean";
}

std::vector<std::string> TuneJob::variable_names() const {
  std::vector<std::string> n;
  for (const auto& v : variables) n.push_back(v.key);
  return n;
}

Vec TuneJob::initial_point() const {
  Vec x(static_cast<Eigen::Index>(variables.size()));
  for (size_t i = 0; i < variables.size(); ++i) x(static_cast<Eigen::Index>(i)) = variables[i].initial;
  return x;
}

SearchSpace TuneJob::space() const {
  SearchSpace sp;
  const auto n = static_cast<Eigen::Index>(variables.size());
  sp.lower.resize(n);
  sp.upper.resize(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    sp.lower(i) = variables[static_cast<size_t>(i)].lower;
    sp.upper(i) = variables[static_cast<size_t>(i)].upper;
    sp.log_scale.push_back(variables[static_cast<size_t>(i)].log);
  }
  return sp;
}

std::vector<std::pair<std::string, double>> TuneJob::assignment(const Vec& x) const {
  FLEXARM_CHECK(x.size() == static_cast<Eigen::Index>(variables.size()), "assignment: wrong number of values");
  std::vector<std::pair<std::string, double>> a;
  for (size_t i = 0; i < variables.size(); ++i) a.emplace_back(variables[i].key, x(static_cast<Eigen::Index>(i)));
  return a;
}

TuneJob load_tune_job(const std::string& path, const TuneJobOverrides& overrides) {
  return load_from(YamlReader::load_file(path), path, std::filesystem::path(path).parent_path().string(), overrides);
}

TuneJob load_tune_job_text(const std::string& text, const std::string& source, const std::string& base_dir,
                           const TuneJobOverrides& overrides) {
  return load_from(YamlReader::load_text(text, source), source, base_dir, overrides);
}

std::string to_yaml(const TuneJob& job) {
  YAML::Node root(YAML::NodeType::Map);
  root["name"] = job.name;
  root["seed"] = job.seed;
  root["problem"] = YAML::Load(to_yaml(job.base));
  root["controller"] = job.controller;
  for (const auto& v : job.variables) {
    YAML::Node n(YAML::NodeType::Map);
    n["key"] = v.key;
    n["lower"] = v.lower;
    n["upper"] = v.upper;
    n["log"] = v.log;
    n["initial"] = v.initial;
    n.SetStyle(YAML::EmitterStyle::Flow);
    root["variables"].push_back(n);
  }
  for (const auto& s : job.scenarios) {
    YAML::Node n(YAML::NodeType::Map);
    n["name"] = s.name;
    n["problem"] = YAML::Load(s.overlay_yaml);
    for (const auto& [k, v] : s.set) n["set"][k] = v;
    root["scenarios"].push_back(n);
  }
  for (const auto& [k, w] : job.objective.weights) root["objective"]["terms"][k] = w;
  using A = TuneObjective::Aggregate;
  root["objective"]["aggregate"] = job.objective.aggregate == A::kWorst ? "worst" : job.objective.aggregate == A::kCvar ? "cvar" : "mean";
  if (job.objective.aggregate == TuneObjective::Aggregate::kCvar) root["objective"]["cvar_alpha"] = job.objective.cvar_alpha;
  root["objective"]["normalise"] = job.objective.normalise ? "start" : "none";
  root["constraints"]["peak_torque"] = job.constraints.peak_torque;
  root["constraints"]["joint_range"] = job.constraints.joint_range;
  root["constraints"]["stability"] = job.constraints.stability;
  root["constraints"]["max_growth_rate"] = job.constraints.max_growth_rate;
  auto s = root["search"];
  s["algorithm"] = job.search.algorithm;
  s["local_algorithm"] = job.search.local_algorithm;
  s["starts"] = job.starts;
  s["max_evaluations"] = job.search.max_evaluations;
  s["max_time_s"] = job.search.max_time_s;
  s["xtol_rel"] = job.search.xtol_rel;
  s["ftol_rel"] = job.search.ftol_rel;
  s["initial_step"] = job.search.initial_step;
  root["compare"] = job.compare;
  return "# Fully resolved tuning job (flexarm tune); flexarm tune reads it back unchanged.\n" + emit(root, false) + "\n";
}

}  // namespace flexarm
