#include "flexarm/riccati/riccati.hpp"
#include "flexarm/learning_job/learn_problem.hpp"

#include "flexarm/control/arm_lqr.hpp"
#include "flexarm/schema/problem_setup.hpp"

#include <cmath>
#include <filesystem>

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include "flexarm/core/error.hpp"
#include "flexarm/schema/problem.hpp"
#include "flexarm/io/yaml_reader.hpp"

namespace flexarm {
namespace {

using io::YamlReader;

std::optional<Exploration::Kind> parse_kind(const std::string& s) {
  for (auto k : {Exploration::Kind::kNone, Exploration::Kind::kGaussian, Exploration::Kind::kMultiSine})
    if (s == to_string(k)) return k;
  return std::nullopt;
}

void read_learn_section(const YamlReader& l, LearnProblem& lp) {
  l.expect_map({"algorithms", "seed", "max_iterations", "tol", "samples", "interval", "resets", "reset_scale", "reuse_data",
                "gradient", "rank_tol", "exploration", "probing", "scaling"});
  LearnSettings& s = lp.settings;
  const std::string scaling = l.get_string("scaling", "auto");
  if (scaling != "auto" && scaling != "none")
    l.child("scaling").fail(fmt::format("must be 'auto' (Bryson's scales of Q and R) or 'none', got '{}'", scaling));
  lp.auto_scaling = scaling == "auto";
  if (l.has("algorithms")) {
    const YamlReader a = l.child("algorithms");
    std::vector<std::string> names;
    if (a.node().IsScalar()) {
      names.push_back(a.as_string());
    } else {
      a.expect_sequence();
      for (std::size_t i = 0; i < a.size(); ++i) names.push_back(a.item(i).as_string());
    }
    lp.algorithms.clear();
    for (std::size_t i = 0; i < names.size(); ++i) {
      if (names[i] == "all") {
        lp.algorithms = all_learn_algorithms();
        break;
      }
      const auto alg = parse_learn_algorithm(names[i]);
      if (!alg) {
        std::string list;
        for (auto x : all_learn_algorithms()) list += std::string(list.empty() ? "" : ", ") + to_string(x);
        (a.node().IsScalar() ? a : a.item(i)).fail(fmt::format("unknown algorithm '{}' (one of: {}, all)", names[i], list));
      }
      lp.algorithms.push_back(*alg);
    }
  }
  if (l.has("seed")) {
    const long v = l.get_integer("seed");
    if (v < 0) l.child("seed").fail(fmt::format("must be >= 0, got {}", v));
    lp.seed = static_cast<std::uint64_t>(v);
  }
  auto positive_int = [&](const char* key, int fallback, int min) {
    const long v = l.get_integer(key, fallback);
    if (v < min) l.child(key).fail(fmt::format("must be >= {}, got {}", min, v));
    return static_cast<int>(v);
  };
  auto positive = [&](const YamlReader& r, const char* key, double fallback) {
    const double v = r.get_double(key, fallback);
    if (!(v > 0)) r.child(key).fail(fmt::format("must be > 0, got {}", v));
    return v;
  };
  s.max_iterations = positive_int("max_iterations", s.max_iterations, 1);
  s.samples = positive_int("samples", s.samples, 0);
  s.tol = positive(l, "tol", s.tol);
  s.interval = positive(l, "interval", s.interval);
  s.reset_scale = positive(l, "reset_scale", s.reset_scale);
  s.rank_tol = positive(l, "rank_tol", s.rank_tol);
  s.reuse_data = l.get_bool("reuse_data", s.reuse_data);
  s.resets = l.get_bool("resets", s.resets);
  if (l.has("gradient")) {
    const YamlReader g = l.child("gradient");
    g.expect_map({"gain", "max_samples", "tol"});
    s.gradient_gain = positive(g, "gain", s.gradient_gain);
    s.gradient_tol = positive(g, "tol", s.gradient_tol);
    const long ms = g.get_integer("max_samples", s.gradient_max_samples);
    if (ms < 1) g.child("max_samples").fail(fmt::format("must be >= 1, got {}", ms));
    s.gradient_max_samples = ms;
  }
  for (const char* key : {"exploration", "probing"}) {
    if (!l.has(key)) continue;
    const YamlReader e = l.child(key);
    e.expect_map({"kind", "amplitude", "sines", "max_frequency", "substeps"});
    Exploration& x = std::string(key) == "exploration" ? lp.exploration : lp.probing;
    if (e.has("kind")) {
      const std::string k = e.get_string("kind");
      const auto kind = parse_kind(k);
      if (!kind) e.child("kind").fail(fmt::format("must be none, gaussian or multisine, got '{}'", k));
      x.kind = *kind;
    }
    x.amplitude = e.get_double("amplitude", x.amplitude);
    if (x.amplitude < 0) e.child("amplitude").fail(fmt::format("must be >= 0, got {}", x.amplitude));
    const long sines = e.get_integer("sines", x.sines);
    if (sines < 1) e.child("sines").fail(fmt::format("must be >= 1, got {}", sines));
    x.sines = static_cast<int>(sines);
    x.max_frequency = positive(e, "max_frequency", x.max_frequency);
    const long sub = e.get_integer("substeps", x.substeps);
    if (sub < 1) e.child("substeps").fail(fmt::format("must be >= 1, got {}", sub));
    x.substeps = static_cast<int>(sub);
  }
}

void read_tlfm_source(const YamlReader& root, const std::string& path, LearnProblem& lp) {
  for (const char* k : {"A", "B", "Q", "R", "time_domain", "discount", "discount_rate", "initial_gain_K0"})
    if (root.has(k))
      root.child(k).fail("is taken from the TLFM problem's controllers.rl with tlfm: (remove it)");
  const YamlReader t = root.child("tlfm");
  t.expect_map({"problem", "payload_mass", "duration", "period", "probing_std", "reference"});
  TlfmSource src;
  const std::string rel = t.get_string("problem");
  const auto file = std::filesystem::path(path).parent_path() / rel;
  src.problem = file.lexically_normal().string();
  if (!std::filesystem::exists(src.problem)) t.child("problem").fail(fmt::format("no such file: {}", src.problem));
  const Problem tp = load_problem(src.problem);
  if (!tp.controllers.defines("rl")) t.child("problem").fail("the problem defines no controllers.rl (its inner loop and K0)");
  src.payload_mass = t.get_double("payload_mass", tp.plant.payload.mass);
  if (!(src.payload_mass >= 0)) t.child("payload_mass").fail(fmt::format("must be >= 0, got {}", src.payload_mass));
  auto positive = [&](const char* key, double fallback) {
    const double v = t.get_double(key, fallback);
    if (!(v > 0)) t.child(key).fail(fmt::format("must be > 0, got {}", v));
    return v;
  };
  src.duration = positive("duration", src.duration);
  src.period = positive("period", tp.controllers.rl.period);
  src.probing_std = t.get_double("probing_std", src.probing_std);
  src.reference = t.get_string("reference", src.reference);
  if (src.reference != "hold" && src.reference != "problem")
    t.child("reference").fail(fmt::format("must be hold or problem, got '{}'", src.reference));
  if (!(src.probing_std >= 0)) t.child("probing_std").fail(fmt::format("must be >= 0, got {}", src.probing_std));
  // The nominal sampled error model and the RL controller's cost and K0.
  ActorCriticOptions o = rl_options(tp.controllers.rl, tp.seed);
  const double T = src.period;
  RiccatiProblem& p = lp.plant;
  p.domain = TimeDomain::kDiscrete;
  sampled_error_model(T, p.A, p.B);
  p.Q = Mat(o.Q.asDiagonal()) * T;
  p.R = Mat(o.R.asDiagonal()) * T;
  p.discount = std::exp(-o.discount_rate * T);
  lp.K0 = o.K0;
  lp.sample_time = T;
  lp.tlfm = src;
  lp.algorithms = {LearnAlgorithm::kQLearning};
}

void read_tlfm_modal_source(const YamlReader& root, const std::string& path, LearnProblem& lp) {
  for (const char* k : {"A", "B", "Q", "R", "time_domain", "discount", "discount_rate", "initial_gain_K0", "tlfm", "csv"})
    if (root.has(k)) root.child(k).fail("is taken from the TLFM problem with tlfm_modal: (remove it)");
  const YamlReader t = root.child("tlfm_modal");
  t.expect_map({"problem", "payload_mass", "duration", "probing", "state"});
  TlfmModalSource src;
  const auto file = std::filesystem::path(path).parent_path() / t.get_string("problem");
  src.problem = file.lexically_normal().string();
  if (!std::filesystem::exists(src.problem)) t.child("problem").fail(fmt::format("no such file: {}", src.problem));
  Problem tp = load_problem(src.problem);
  tp.controllers.rl_modal.K0 = "pd";  // the behaviour: the problem's joint PD + probing
  src.payload_mass = t.get_double("payload_mass", tp.plant.payload.mass);
  if (!(src.payload_mass >= 0)) t.child("payload_mass").fail(fmt::format("must be >= 0, got {}", src.payload_mass));
  src.duration = t.get_double("duration", src.duration);
  if (!(src.duration > 0)) t.child("duration").fail(fmt::format("must be > 0, got {}", src.duration));
  src.probing = t.get_double("probing", src.probing);
  if (!(src.probing > 0 && src.probing <= 1))
    t.child("probing").fail(fmt::format("is a fraction of the torque limits in (0, 1], got {}", src.probing));
  src.state = t.get_string("state", src.state);
  if (src.state != "true" && src.state != "estimate")
    t.child("state").fail(fmt::format("must be 'true' or 'estimate' (the problem's sensors), got '{}'", src.state));
  // The physics at the carried payload, sampled with the learner's cost, in the LQR's scaled coordinates.
  const ArmModel model(tp.plant);
  const LqrWeights w = lqr_weights(tp, model);
  PayloadParams carried = tp.plant.payload;
  carried.mass = src.payload_mass;
  const ArmLqr d = sample_arm(model, model.inertia_terms(carried), linearization_point(tp, model), w,
                              tp.simulation.control_period, false);
  const Mat Sx = w.x_scale.asDiagonal(), Su = w.u_scale.asDiagonal();
  const Mat Sxi = w.x_scale.cwiseInverse().asDiagonal(), Sui = w.u_scale.cwiseInverse().asDiagonal();
  RiccatiProblem& p = lp.plant;
  p.domain = TimeDomain::kDiscrete;
  p.A = Sxi * d.sampled.Ad * Sx;
  p.B = Sxi * d.sampled.Bd * Su;
  p.Q = Sx * d.sampled.Qd * Sx;
  p.R = Su * d.sampled.Rd * Su;
  lp.K0 = Sui * rl_modal_initial_gain(tp, model) * Sx;
  lp.sample_time = tp.simulation.control_period;
  lp.tlfm_modal = src;
  lp.algorithms = {LearnAlgorithm::kQLearning};
}

}  // namespace

LearnProblem load_learn_problem(const std::string& path) {
  const YamlReader root = YamlReader::load_file(path);
  if (root.has("plant") && root.has("controllers"))
    throw InputError(fmt::format("{}: this is an arm problem (plant, controllers); flexarm learn reads learning "
                                 "problems (problems/learn/), whose tlfm: or tlfm_modal: source names an arm problem",
                                 path));
  root.expect_map({"name", "tlfm", "tlfm_modal", "csv", "A", "B", "Q", "R", "time_domain", "discount", "discount_rate", "initial_gain_K0", "x0",
                   "sample_time", "learn",
                   // descriptive keys of ../shared/data/rl, accepted and ignored (data: see below)
                   "id", "source", "where_found", "paper", "problem", "algorithm", "printed_output", "computed_here",
                   "notes", "description", "data", "exploration_noise", "stopping"});
  LearnProblem lp;
  lp.name = root.get_string("name", root.has("id") ? root.get_string("id")
                                                   : std::filesystem::path(path).stem().string());
  if (root.has("tlfm") || root.has("tlfm_modal")) {
    if (root.has("tlfm_modal"))
      read_tlfm_modal_source(root, path, lp);
    else
      read_tlfm_source(root, path, lp);
    if (root.has("learn")) read_learn_section(root.child("learn"), lp);
    for (auto a : lp.algorithms)
      if (a != LearnAlgorithm::kQLearning)
        root.child("learn").child("algorithms").fail(fmt::format(
            "'{}' needs to query the plant; on recorded TLFM data only q-learning runs", to_string(a)));
    return lp;
  }
  RiccatiProblem& p = lp.plant;
  p.A = root.get_matrix("A");
  p.B = root.get_matrix("B");
  p.Q = root.get_matrix("Q");
  p.R = root.get_matrix("R");
  const std::string domain = root.get_string("time_domain", "continuous");
  if (domain != "continuous" && domain != "discrete")
    root.child("time_domain").fail(fmt::format("must be continuous or discrete, got '{}'", domain));
  p.domain = domain == "discrete" ? TimeDomain::kDiscrete : TimeDomain::kContinuous;
  if (root.has("discount") && !root.node()["discount"].IsNull()) {
    p.discount = root.get_double("discount");
    if (!(p.discount > 0 && p.discount <= 1))
      root.child("discount").fail(fmt::format("must be in (0, 1], got {}", p.discount));
    if (p.domain == TimeDomain::kContinuous && p.discount != 1.0)
      root.child("discount").fail("is the per-step factor of a discrete-time problem; use discount_rate [1/s] here");
  }
  if (root.has("discount_rate")) {
    p.discount_rate = root.get_double("discount_rate");
    if (p.discount_rate < 0) root.child("discount_rate").fail(fmt::format("must be >= 0, got {}", p.discount_rate));
    if (p.domain == TimeDomain::kDiscrete && p.discount_rate != 0)
      root.child("discount_rate").fail("is the rate of a continuous-time problem; use discount (gamma) here");
  }
  const auto n = p.A.rows(), m = p.B.cols();
  auto shape = [&](const Mat& M, Eigen::Index r, Eigen::Index c, const char* key) {
    if (M.rows() != r || M.cols() != c)
      root.child(key).fail(fmt::format("is {}x{}, expected {}x{} (A is {}x{}, B is {}x{})", M.rows(), M.cols(), r, c,
                                       p.A.rows(), p.A.cols(), p.B.rows(), m));
  };
  shape(p.A, n, n, "A");
  shape(p.B, n, m, "B");
  shape(p.Q, n, n, "Q");
  shape(p.R, m, m, "R");
  // The Riccati solver's own checks (symmetry of Q and R, magnitudes), named at the file.
  if (const std::string why = invalid_riccati_problem(p); !why.empty()) root.fail(why);
  if (root.has("initial_gain_K0") && !root.node()["initial_gain_K0"].IsNull()) {
    lp.K0 = root.get_matrix("initial_gain_K0");
    shape(lp.K0, m, n, "initial_gain_K0");
  }
  if (root.has("x0") && !root.node()["x0"].IsNull()) {
    const auto v = root.get_doubles("x0", n);
    lp.x0 = Eigen::Map<const Vec>(v.data(), n);
  }
  if (root.has("sample_time")) {
    lp.sample_time = root.get_double("sample_time");
    if (!(lp.sample_time > 0)) root.child("sample_time").fail(fmt::format("must be > 0, got {}", lp.sample_time));
  }
  // The data collection's settings (Jiang & Jiang's run): interval T and the number of intervals N.
  if (root.has("data") && root.child("data").is_map()) {
    const YamlReader d = root.child("data");
    if (d.has("interval_T_s")) lp.settings.interval = d.get_double("interval_T_s");
    if (d.has("num_intervals_N")) lp.settings.samples = static_cast<int>(d.get_integer("num_intervals_N"));
    lp.settings.resets = false;  // the collection's runs are one trajectory from x0
  }
  if (root.has("learn")) read_learn_section(root.child("learn"), lp);
  if (root.has("csv")) {
    const YamlReader c = root.child("csv");
    c.expect_map({"file", "states", "inputs"});
    if (p.domain != TimeDomain::kDiscrete) c.fail("a CSV log is learned in discrete time: set time_domain: discrete");
    CsvSource src;
    src.file = (std::filesystem::path(path).parent_path() / c.get_string("file")).lexically_normal().string();
    for (const char* key : {"states", "inputs"}) {
      const YamlReader l = c.child(key);
      l.expect_sequence(std::string(key) == "states" ? n : m);
      for (std::size_t i = 0; i < l.size(); ++i)
        (std::string(key) == "states" ? src.states : src.inputs).push_back(l.item(i).as_string());
    }
    if (lp.K0.size() == 0) root.fail("a CSV log needs initial_gain_K0 (the gain the log was recorded with)");
    lp.csv = src;
    lp.algorithms = {LearnAlgorithm::kQLearning};
  }
  return lp;
}

namespace {
YAML::Node matrix_node(const Mat& M) {
  YAML::Node n(YAML::NodeType::Sequence);
  for (Eigen::Index i = 0; i < M.rows(); ++i) {
    YAML::Node r(YAML::NodeType::Sequence);
    r.SetStyle(YAML::EmitterStyle::Flow);
    for (Eigen::Index j = 0; j < M.cols(); ++j) r.push_back(M(i, j));
    n.push_back(r);
  }
  return n;
}
}  // namespace

std::string to_yaml(const LearnProblem& lp) {
  YAML::Node root;
  root["name"] = lp.name;
  const RiccatiProblem& p = lp.plant;
  const bool from_tlfm = lp.tlfm || lp.tlfm_modal;
  if (!from_tlfm) {  // with tlfm / tlfm_modal: the nominal model comes from the TLFM problem
    root["time_domain"] = p.domain == TimeDomain::kDiscrete ? "discrete" : "continuous";
    root["A"] = matrix_node(p.A);
    root["B"] = matrix_node(p.B);
    root["Q"] = matrix_node(p.Q);
    root["R"] = matrix_node(p.R);
    if (p.domain == TimeDomain::kDiscrete)
      root["discount"] = p.discount;
    else
      root["discount_rate"] = p.discount_rate;
    if (lp.K0.size()) root["initial_gain_K0"] = matrix_node(lp.K0);
  }
  if (lp.x0.size()) {
    YAML::Node x(YAML::NodeType::Sequence);
    x.SetStyle(YAML::EmitterStyle::Flow);
    for (Eigen::Index i = 0; i < lp.x0.size(); ++i) x.push_back(lp.x0(i));
    root["x0"] = x;
  }
  if (!from_tlfm) root["sample_time"] = lp.sample_time;
  if (lp.tlfm_modal) {
    root["tlfm_modal"]["problem"] = std::filesystem::absolute(lp.tlfm_modal->problem).string();
    root["tlfm_modal"]["payload_mass"] = lp.tlfm_modal->payload_mass;
    root["tlfm_modal"]["duration"] = lp.tlfm_modal->duration;
    root["tlfm_modal"]["probing"] = lp.tlfm_modal->probing;
    root["tlfm_modal"]["state"] = lp.tlfm_modal->state;
  }
  if (lp.tlfm) {
    root["tlfm"]["problem"] = std::filesystem::absolute(lp.tlfm->problem).string();
    root["tlfm"]["payload_mass"] = lp.tlfm->payload_mass;
    root["tlfm"]["duration"] = lp.tlfm->duration;
    root["tlfm"]["period"] = lp.tlfm->period;
    root["tlfm"]["probing_std"] = lp.tlfm->probing_std;
    root["tlfm"]["reference"] = lp.tlfm->reference;
  }
  if (lp.csv) {
    root["csv"]["file"] = std::filesystem::absolute(lp.csv->file).string();
    for (const auto& x : lp.csv->states) root["csv"]["states"].push_back(x);
    for (const auto& x : lp.csv->inputs) root["csv"]["inputs"].push_back(x);
  }
  YAML::Node l;
  YAML::Node algs(YAML::NodeType::Sequence);
  algs.SetStyle(YAML::EmitterStyle::Flow);
  std::vector<LearnAlgorithm> a = lp.algorithms;
  if (a.empty()) a.push_back(default_learn_algorithm(p.domain));
  for (auto x : a) algs.push_back(to_string(x));
  l["algorithms"] = algs;
  l["seed"] = lp.seed;
  const LearnSettings& s = lp.settings;
  l["max_iterations"] = s.max_iterations;
  l["tol"] = s.tol;
  l["samples"] = s.samples;
  l["scaling"] = lp.auto_scaling ? "auto" : "none";
  l["interval"] = s.interval;
  l["resets"] = s.resets;
  l["reset_scale"] = s.reset_scale;
  l["reuse_data"] = s.reuse_data;
  l["gradient"]["gain"] = s.gradient_gain;
  l["gradient"]["max_samples"] = s.gradient_max_samples;
  l["gradient"]["tol"] = s.gradient_tol;
  l["rank_tol"] = s.rank_tol;
  for (const char* key : {"exploration", "probing"}) {
    const Exploration& x = std::string(key) == "exploration" ? lp.exploration : lp.probing;
    l[key]["kind"] = to_string(x.kind);
    l[key]["amplitude"] = x.amplitude;
    l[key]["sines"] = x.sines;
    l[key]["max_frequency"] = x.max_frequency;
    l[key]["substeps"] = x.substeps;
  }
  root["learn"] = l;
  YAML::Emitter out;
  out.SetDoublePrecision(17);
  out << root;
  return std::string(out.c_str()) + "\n";
}

}  // namespace flexarm
