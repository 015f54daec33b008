// flexarm linearize PROBLEM [--q q] [--outputs ...] [--controller NAME]: the arm's linear model and its
// linear analysis (poles, zeros, PBH, Bode; with a controller, the sampled loop's margins).
#include <cmath>
#include <optional>
#include <iostream>
#include <set>
#include <sstream>

#include <limits>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <nlohmann/json.hpp>

#include "cli/commands.hpp"
#include "cli/problem_options.hpp"
#include "flexarm/analysis/linear_system.hpp"
#include "flexarm/analysis/loop_margins.hpp"
#include "flexarm/core/error.hpp"
#include "flexarm/core/zoh.hpp"
#include "flexarm/control/sensors.hpp"
#include "flexarm/io/atomic_output.hpp"
#include "flexarm/schema/controller_registry.hpp"
#include "flexarm/io/csv.hpp"
#include "flexarm/io/json.hpp"
#include "flexarm/io/gnuplot.hpp"
#include "flexarm/io/script_string.hpp"
#include "flexarm/schema/problem_setup.hpp"
#include "flexarm/schema/run_output.hpp"
#include "flexarm/model/arm_dynamics.hpp"
#include "flexarm/simulation/sampled_loop.hpp"
#include "flexarm/io/versions.hpp"

namespace flexarm::cli {
namespace {

struct LinearizeArgs {
  std::string problem, controller, out;
  std::vector<std::string> sets, outputs{"theta1", "theta2", "tip_defl1", "tip_defl2"}, bode;
  std::vector<double> q;
  int points{400};
  bool json{false}, no_plots{false}, force{false};
};

const std::vector<std::string> kOutputNames = {"theta1", "theta2", "dtheta1", "dtheta2", "tip_defl1", "tip_defl2",
                                               "strain1", "strain2"};

/// The output rows y = C x of the named outputs (angles, rates, tip deflections, root curvatures).
Mat output_matrix(const ArmModel& model, const std::vector<std::string>& names) {
  const int n = model.nq();
  SensorSpec all;
  all.tip = true;
  const SensorModel sensors = make_sensor_model(model, all);
  Mat C = Mat::Zero(static_cast<Eigen::Index>(names.size()), 2 * n);
  std::set<std::string> seen;
  for (size_t r = 0; r < names.size(); ++r) {
    const std::string& o = names[r];
    const auto row = static_cast<Eigen::Index>(r);
    if (!seen.insert(o).second) throw InputError(fmt::format("--outputs: '{}' is given twice", o));
    if (o == "theta1" || o == "theta2") {
      C(row, o.back() - '1') = 1.0;
    } else if (o == "dtheta1" || o == "dtheta2") {
      C(row, n + (o.back() - '1')) = 1.0;
    } else if (o == "tip_defl1" || o == "tip_defl2" || o == "strain1" || o == "strain2") {
      const std::string sensor = o[0] == 't' ? fmt::format("tip{}", o.back()) : o;
      const auto it = std::find(sensors.names.begin(), sensors.names.end(), sensor);
      if (it == sensors.names.end())
        throw InputError(fmt::format("--outputs: '{}': link {} is rigid (modes: 0), it has no deflection", o, o.back()));
      C.row(row) = sensors.C.row(it - sensors.names.begin());
    } else {
      throw InputError(fmt::format("--outputs: '{}' is not an output (one of {})", o, fmt::join(kOutputNames, ", ")));
    }
  }
  return C;
}

/// "tau1:theta1" pairs (default: every input with every output) as (input, output) indices.
std::vector<std::pair<int, int>> bode_pairs(const std::vector<std::string>& spec, const StateSpace& sys) {
  std::vector<std::pair<int, int>> pairs;
  if (spec.empty()) {
    for (int j = 0; j < sys.nu(); ++j)
      for (int i = 0; i < sys.ny(); ++i) pairs.emplace_back(j, i);
    return pairs;
  }
  for (const auto& s : spec) {
    const auto colon = s.find(':');
    const std::string in = s.substr(0, colon), out = colon == std::string::npos ? "" : s.substr(colon + 1);
    const auto ji = std::find(sys.inputs.begin(), sys.inputs.end(), in);
    const auto oi = std::find(sys.outputs.begin(), sys.outputs.end(), out);
    if (colon == std::string::npos || ji == sys.inputs.end() || oi == sys.outputs.end())
      throw InputError(fmt::format("--bode '{}': expected INPUT:OUTPUT with INPUT one of {} and OUTPUT one of --outputs ({})",
                                   s, fmt::join(sys.inputs, ", "), fmt::join(sys.outputs, ", ")));
    pairs.emplace_back(static_cast<int>(ji - sys.inputs.begin()), static_cast<int>(oi - sys.outputs.begin()));
  }
  return pairs;
}

nlohmann::json complex_json(Complex c) { return {c.real(), c.imag()}; }

nlohmann::json roots_json(const std::vector<Root>& roots) {
  nlohmann::json a = nlohmann::json::array();
  for (const Root& r : roots)
    a.push_back({{"value", complex_json(r.value)}, {"s", complex_json(r.s)}, {"freq_hz", r.freq_hz},
                 {"damping", json_number(r.damping)}});
  return a;
}

nlohmann::json margins_json(const LoopMargins& m) {
  nlohmann::json j;
  j["closed_loop_stable"] = m.closed_loop_stable;
  auto cross = [](const std::vector<Crossover>& v, bool gain) {
    nlohmann::json a = nlohmann::json::array();
    for (const auto& c : v)
      a.push_back(gain ? nlohmann::json{{"freq_hz", c.omega / (2 * M_PI)}, {"factor", c.margin}, {"db", decibels(c.margin)}}
                       : nlohmann::json{{"freq_hz", c.omega / (2 * M_PI)}, {"phase_deg", c.margin}});
    return a;
  };
  j["phase_crossovers"] = cross(m.phase_crossovers, true);
  j["gain_crossovers"] = cross(m.gain_crossovers, false);
  j["gain_margin_db"] = m.gain_margin ? json_number(decibels(m.gain_margin->margin)) : nlohmann::json(nullptr);
  j["gain_margin_freq_hz"] = m.gain_margin ? nlohmann::json(m.gain_margin->omega / (2 * M_PI)) : nlohmann::json(nullptr);
  j["phase_margin_deg"] = m.phase_margin ? nlohmann::json(m.phase_margin->margin) : nlohmann::json(nullptr);
  j["phase_margin_freq_hz"] = m.phase_margin ? nlohmann::json(m.phase_margin->omega / (2 * M_PI)) : nlohmann::json(nullptr);
  j["disk_margin"] = {{"alpha", m.disk_alpha},
                      {"freq_hz", m.disk_omega / (2 * M_PI)},
                      {"gain_factors", {m.disk_gain_low, json_number(m.disk_gain_high)}},
                      {"phase_deg", m.disk_phase_deg}};
  if (!m.note.empty()) j["note"] = m.note;
  return j;
}

std::string octave_matrix(const std::string& name, const Mat& M) {
  std::string s = name + " = [";
  for (Eigen::Index i = 0; i < M.rows(); ++i) {
    for (Eigen::Index k = 0; k < M.cols(); ++k) s += fmt::format("{}{:.17g}", k ? " " : "", M(i, k));
    s += i + 1 < M.rows() ? ";\n     " : "";
  }
  return s + "];\n";
}

std::string octave_names(const std::string& name, const std::vector<std::string>& v) {
  std::string s = name + " = {";
  for (size_t i = 0; i < v.size(); ++i) s += fmt::format("{}{}", i ? ", " : "", octave_string(v[i]));
  return s + "};\n";
}

/// Phase [deg] along a frequency grid, unwrapped (continuous across ±180°).
std::vector<double> unwrapped_phase(const std::vector<Complex>& g) {
  std::vector<double> p(g.size());
  double offset = 0.0;
  for (size_t k = 0; k < g.size(); ++k) {
    double a = std::arg(g[k]) * 180.0 / M_PI;
    if (k > 0) {
      while (a + offset - p[k - 1] > 180.0) offset -= 360.0;
      while (a + offset - p[k - 1] < -180.0) offset += 360.0;
    }
    p[k] = a + offset;
  }
  return p;
}

/// A Bode table: freq_hz, then magnitude [dB] and phase [deg] per curve.
Table bode_table(const std::vector<double>& w, const std::vector<std::string>& names,
                 const std::vector<std::vector<Complex>>& curves) {
  Table t;
  t.columns = {"freq_hz"};
  for (const auto& n : names) {
    t.columns.push_back("mag_db_" + n);
    t.columns.push_back("phase_deg_" + n);
  }
  std::vector<std::vector<double>> phase;
  for (const auto& c : curves) phase.push_back(unwrapped_phase(c));
  for (size_t k = 0; k < w.size(); ++k) {
    std::vector<double> row = {w[k] / (2 * M_PI)};
    for (size_t c = 0; c < curves.size(); ++c) {
      row.push_back(decibels(std::abs(curves[c][k])));
      row.push_back(phase[c][k]);
    }
    t.rows.push_back(row);
  }
  return t;
}

/// A two-panel Bode figure of the curves (name, magnitude column; the phase is the next column).
std::string bode_script(const std::string& data, const std::string& png, const std::string& title,
                        const std::vector<std::pair<std::string, int>>& curves) {
  std::string s = fmt::format(
      "set terminal pngcairo size 1000,800 noenhanced\nset output {}\nset datafile separator ','\n"
      "set multiplot layout 2,1 title {}\nset logscale x\nset grid\nset key outside right\n"
      "set ylabel 'magnitude [dB]'\nplot ",
      script_string(png), script_string(title));
  for (size_t c = 0; c < curves.size(); ++c)
    s += fmt::format("{}{} skip 1 using 1:{} with lines title {}", c ? ", " : "", script_string(data), curves[c].second,
                     script_string(curves[c].first));
  s += "\nset ylabel 'phase [deg]'\nset xlabel 'frequency [Hz]'\nplot ";
  for (size_t c = 0; c < curves.size(); ++c)
    s += fmt::format("{}{} skip 1 using 1:{} with lines title {}", c ? ", " : "", script_string(data),
                     curves[c].second + 1, script_string(curves[c].first));
  return s + "\nunset multiplot\n";
}

void run_linearize(const LinearizeArgs& a, int& exit_code) {
  if (!a.out.empty()) check_output_folder(a.out, (a.force ? ExistingOutput::kReplace : ExistingOutput::kRefuse));
  if (a.points < 10 || a.points > 100000) throw InputError(fmt::format("--points {}: must be in [10, 100000]", a.points));
  const Problem p = load_problem_with(a.problem, a.sets);
  const ArmModel model(p.plant);
  std::optional<ArmModel> design_storage;
  const ArmModel& design = design_model(p, model, design_storage);
  const int n = model.nq();
  Vec q = configuration_arg(a.q, n);
  if (q.tail(n - 2).norm() > 0)
    throw InputError("--q: deflections must be zero (the arm is only in equilibrium undeflected)");
  const SimulationSetup setup = simulation_setup(p, model);
  const double T = p.simulation.control_period;

  // The plant: continuous at q (or, with a controller, at the reference's start), and ZOH-sampled.
  std::unique_ptr<Controller> controller;
  std::optional<SampledLoop> loop;
  if (!a.controller.empty()) {
    if (!p.controllers.defines(a.controller))
      throw InputError(fmt::format("--controller '{}': not defined in {} (defined: {})", a.controller, p.source,
                                   controller_kind_names(", ")));
    if ((a.controller == "lqr" || a.controller == "rl_modal") && !p.sensors.ideal())
      throw InputError(fmt::format("--controller {}: the loop's margins need a static torque map, and the Kalman filter "
                                   "is dynamic (--set sensors.estimator=ideal analyses the state-feedback loop)",
                                   a.controller));
    if (!a.q.empty()) throw InputError("--q and --controller: the loop is linearised at the reference's start; give one");
    controller = make_controller(a.controller, p, design);
    loop = sampled_loop(model, setup, *controller);
    q = loop->x0.head(n);
  }
  const InertiaTerms terms = model.inertia_terms(setup.payload.at(0.0));
  const Linearization lin = linearize(model, terms, q, Vec::Zero(n), loop ? loop->tau0 : Vec2::Zero());
  StateSpace sys;
  sys.A = lin.A;
  sys.B = lin.Bu;
  sys.C = output_matrix(model, a.outputs);
  sys.D = Mat::Zero(sys.C.rows(), 2);
  for (int i = 0; i < 2 * n; ++i) sys.states.push_back(state_name(model, i));
  sys.inputs = {"tau1", "tau2"};
  sys.outputs = a.outputs;
  StateSpace sampled = sys;
  zoh_discretize(sys.A, sys.B, T, sampled.A, sampled.B);
  sampled.T = T;

  const auto pairs = bode_pairs(a.bode, sys);
  const std::vector<Root> pc = poles(sys), pd = poles(sampled);
  const auto pbh = pbh_tests(sys);
  std::optional<std::vector<Complex>> mimo_zeros;
  if (sys.ny() == sys.nu()) mimo_zeros = transmission_zeros(sys);
  std::vector<std::vector<Complex>> pair_zeros;
  for (const auto& [j, i] : pairs) pair_zeros.push_back(transmission_zeros(sys.subsystem({j}, {i})));

  // Frequency responses over a range that shows every pole and zero (and the loops' crossovers).
  std::vector<Complex> all_zeros;
  for (const auto& z : pair_zeros) all_zeros.insert(all_zeros.end(), z.begin(), z.end());
  auto [lo, hi] = frequency_range(sys, all_zeros);
  hi = std::max(hi, M_PI / T);
  const std::vector<double> w = log_frequencies(lo, hi, a.points);
  std::vector<std::string> pair_names;
  std::vector<std::vector<Complex>> curves;
  // One solve per frequency for every pair: G(jω) and G(e^{jωT}) whole, then the pairs' entries (the
  // sampled response is defined up to the Nyquist frequency).
  std::vector<CMat> Gc, Gd;
  for (const double x : w) {
    Gc.push_back(frequency_response(sys, x));
    Gd.push_back(x <= M_PI / T ? frequency_response(sampled, x) : CMat::Constant(sys.ny(), sys.nu(), Complex(NAN, NAN)));
  }
  for (const auto& [j, i] : pairs) {
    pair_names.push_back(sys.inputs[static_cast<size_t>(j)] + "_" + sys.outputs[static_cast<size_t>(i)]);
    pair_names.push_back(pair_names.back() + "_zoh");
    std::vector<Complex> c, d;
    for (size_t k = 0; k < w.size(); ++k) {
      c.push_back(Gc[k](i, j));
      d.push_back(Gd[k](i, j));
    }
    curves.push_back(c);
    curves.push_back(d);
  }

  // The loops: broken at each plant input with the other closed, L_i = −Kc_i (zI − Ad − Bd_o Kc_o)⁻¹ Bd_i.
  nlohmann::json loops = nlohmann::json::array();
  std::vector<std::vector<Complex>> loop_curves;
  std::vector<std::string> loop_names;
  bool stable = true;
  std::vector<Root> closed_poles;
  if (loop) {
    const Eigen::VectorXcd ev = loop->closed().eigenvalues();
    closed_poles = roots_of({ev.data(), ev.data() + ev.size()}, T);
    stable = ev.cwiseAbs().maxCoeff() < 1.0;
    for (int i = 0; i < 2; ++i) {
      const int o = 1 - i;
      StateSpace L;
      L.T = T;
      L.A = loop->Ad + loop->Bd.col(o) * loop->Kc.row(o);
      L.B = loop->Bd.col(i);
      L.C = -loop->Kc.row(i);
      L.D = Mat::Zero(1, 1);
      const LoopMargins m = loop_margins(L);
      nlohmann::json lj = margins_json(m);
      lj["break_at"] = sys.inputs[static_cast<size_t>(i)];
      loops.push_back(lj);
      loop_names.push_back("L_" + sys.inputs[static_cast<size_t>(i)]);
      std::vector<Complex> c;
      for (const double x : w) c.push_back(x <= M_PI / T ? frequency_response(L, x)(0, 0) : Complex(NAN, NAN));
      loop_curves.push_back(c);
    }
  }

  nlohmann::json j;
  j["status"] = stable ? "ok" : "closed_loop_unstable";
  if (!stable) j["status_message"] = "the sampled closed loop has a pole outside the unit circle: no margins (disk margin 0)";
  j["problem"] = p.source;
  j["q"] = std::vector<double>(q.data(), q.data() + n);
  j["payload"] = {{"mass", setup.payload.at(0.0).mass}, {"inertia", setup.payload.at(0.0).inertia}};
  j["control_period"] = T;
  j["states"] = sys.states;
  j["inputs"] = sys.inputs;
  j["outputs"] = sys.outputs;
  j["poles"] = roots_json(pc);
  j["poles_sampled"] = roots_json(pd);
  nlohmann::json pb = nlohmann::json::array();
  for (const auto& t : pbh)
    pb.push_back({{"pole", complex_json(t.pole)},
                  {"controllability", t.controllability},
                  {"observability", t.observability},
                  {"controllable", t.controllability > kPbhTolerance},
                  {"observable", t.observability > kPbhTolerance}});
  j["pbh"] = pb;
  j["transmission_zeros"] = mimo_zeros ? roots_json(roots_of(*mimo_zeros, 0)) : nlohmann::json(nullptr);
  if (!mimo_zeros) j["transmission_zeros_note"] = "the system is not square (outputs != 2): see zeros per pair";
  nlohmann::json pz = nlohmann::json::object();
  for (size_t k = 0; k < pairs.size(); ++k) pz[pair_names[2 * k]] = roots_json(roots_of(pair_zeros[k], 0));
  j["zeros_per_pair"] = pz;
  if (loop) {
    j["controller"] = {{"name", a.controller},
                       {"Kc", json_rows(loop->Kc)},
                       {"tau0", {loop->tau0(0), loop->tau0(1)}},
                       {"linearised", "torque map by central differences from the reset state: integral, adaptation, "
                                      "learning states frozen (simulation/sampled_loop.hpp)"},
                       {"closed_loop_poles", roots_json(closed_poles)},
                       {"spectral_radius", loop->closed().eigenvalues().cwiseAbs().maxCoeff()},
                       {"loops", loops}};
  }
  std::vector<std::string> warnings;
  for (const auto& t : pbh) {
    if (t.controllability <= kPbhTolerance)
      warnings.push_back(fmt::format("pole {:.6g}{:+.6g}i is not controllable from the torques (PBH {:.2e})",
                                     t.pole.real(), t.pole.imag(), t.controllability));
    if (t.observability <= kPbhTolerance)
      warnings.push_back(fmt::format("pole {:.6g}{:+.6g}i is not observable from {} (PBH {:.2e})", t.pole.real(),
                                     t.pole.imag(), fmt::join(sys.outputs, ", "), t.observability));
  }
  j["warnings"] = warnings;

  const auto out_path = a.out.empty() ? new_run_path("results", "linearize-" + p.name) : std::filesystem::path(a.out);
  StagedDirectory dir(out_path, (a.force ? ExistingOutput::kReplace : ExistingOutput::kRefuse));
  const auto& d = dir.path();
  nlohmann::json lm;
  lm["continuous"] = {{"A", json_rows(sys.A)}, {"B", json_rows(sys.B)}, {"C", json_rows(sys.C)}, {"D", json_rows(sys.D)}};
  lm["sampled"] = {{"T", T}, {"A", json_rows(sampled.A)}, {"B", json_rows(sampled.B)}, {"C", json_rows(sampled.C)},
                   {"D", json_rows(sampled.D)}};
  lm["states"] = sys.states;
  lm["inputs"] = sys.inputs;
  lm["outputs"] = sys.outputs;
  if (loop) lm["controller_Kc"] = json_rows(loop->Kc);
  write_file_atomic(d / "linear_model.json", lm.dump(2) + "\n");
  std::string m = fmt::format("% flexarm linearize of {}: x' = A x + B u, y = C x + D u at q = [{}]; Ad, Bd: ZOH at T = {} s\n"
                              "% In Octave/MATLAB: run('linear_model.m'); sys = ss(A, B, C, D); sysd = ss(Ad, Bd, C, D, T);\n",
                              octave_string(p.source), fmt::join(j["q"].get<std::vector<double>>(), ", "), T);
  m += octave_matrix("A", sys.A) + octave_matrix("B", sys.B) + octave_matrix("C", sys.C) + octave_matrix("D", sys.D);
  m += octave_matrix("Ad", sampled.A) + octave_matrix("Bd", sampled.B) + fmt::format("T = {:.17g};\n", T);
  if (loop) m += octave_matrix("Kc", loop->Kc);
  m += octave_names("state_names", sys.states) + octave_names("input_names", sys.inputs) +
       octave_names("output_names", sys.outputs);
  write_file_atomic(d / "linear_model.m", m);
  write_file_atomic(d / "bode.csv", to_csv(bode_table(w, pair_names, curves)));
  if (loop) write_file_atomic(d / "loops.csv", to_csv(bode_table(w, loop_names, loop_curves)));
  write_file_atomic(d / "problem.resolved.yaml", to_yaml(p));
  write_file_atomic(d / "versions.json", versions_json());
  std::string plot_note;
  if (!a.no_plots) {
    std::filesystem::create_directories(d / "plots");
    // bode.csv: per pair the continuous magnitude and phase, then the sampled ones (4 columns a pair).
    std::vector<std::pair<std::string, int>> continuous, gains;
    for (size_t k = 0; k < pairs.size(); ++k) continuous.emplace_back(pair_names[2 * k], static_cast<int>(2 + 4 * k));
    plot_note = run_gnuplot(d / "plots", "bode",
                            bode_script("../bode.csv", "bode.png",
                                        fmt::format("{} linearised at q = [{}] (continuous)", p.name,
                                                    fmt::join(j["q"].get<std::vector<double>>(), ", ")),
                                        continuous));
    for (size_t k = 0; k < loop_names.size(); ++k) gains.emplace_back(loop_names[k], static_cast<int>(2 + 2 * k));
    if (loop && plot_note.empty())
      plot_note = run_gnuplot(d / "plots", "loops",
                              bode_script("../loops.csv", "loops.png",
                                          fmt::format("{}: loop gains broken at each plant input (sampled, T = {} s)",
                                                      a.controller, T),
                                          gains));
  }
  if (a.no_plots) {
    j["figures"] = "skipped (--no-plots)";
  } else if (!plot_note.empty()) {
    j["figures"] = plot_note;
  } else {
    j["figures"] = loop ? std::vector<std::string>{"plots/bode.png", "plots/loops.png"} : std::vector<std::string>{"plots/bode.png"};
  }
  write_file_atomic(d / "summary.json", j.dump(2) + "\n");
  dir.commit();
  exit_code = stable ? kExitOk : kExitNotOk;

  if (a.json) {
    j["results"] = out_path.string();
    std::cout << j.dump(2) << "\n";
    return;
  }
  fmt::print("linearize {} at q = [{:.6g}], payload {} kg; {} states, inputs tau1, tau2, outputs {}\n\n", printable(p.name),
             fmt::join(j["q"].get<std::vector<double>>(), ", "), setup.payload.at(0.0).mass, 2 * n,
             fmt::join(sys.outputs, ", "));
  fmt::print("{:>26} {:>11} {:>9} {:>10} {:>10}\n", "pole (continuous)", "freq [Hz]", "damping", "PBH ctrb", "PBH obsv");
  for (size_t k = 0; k < pc.size(); ++k) {
    const auto it = std::find_if(pbh.begin(), pbh.end(), [&](const PbhTest& t) { return t.pole == pc[k].value; });
    fmt::print("{:>12.6g} {:>+12.6g}i {:>11.5f} {:>9} {:>10.2e} {:>10.2e}\n", pc[k].value.real(), pc[k].value.imag(),
               pc[k].freq_hz, std::isnan(pc[k].damping) ? std::string("rigid") : fmt::format("{:.4f}", pc[k].damping),
               it->controllability, it->observability);
  }
  if (mimo_zeros) {
    fmt::print("\ntransmission zeros ({} -> {}):", fmt::join(sys.inputs, ", "), fmt::join(sys.outputs, ", "));
    for (const Root& r : roots_of(*mimo_zeros, 0)) fmt::print(" {:.6g}{:+.6g}i", r.value.real(), r.value.imag());
    fmt::print("\n");
  }
  for (size_t k = 0; k < pairs.size(); ++k) {
    fmt::print("zeros {:<18}", pair_names[2 * k]);
    const auto z = roots_of(pair_zeros[k], 0);
    if (z.empty()) fmt::print(" none");
    for (const Root& r : z) fmt::print(" {:.5g} Hz", r.freq_hz);
    fmt::print("\n");
  }
  if (loop) {
    fmt::print("\n{} linearised (Kc, states frozen), sampled at {} s: spectral radius {:.9g} ({})\n", a.controller, T,
               loop->closed().eigenvalues().cwiseAbs().maxCoeff(), stable ? "stable" : "UNSTABLE");
    fmt::print("{:>10} {:>14} {:>12} {:>14} {:>12} {:>12} {:>20}\n", "break at", "gain margin dB", "at [Hz]",
               "phase margin", "at [Hz]", "disk alpha", "disk gain / phase");
    for (const auto& l : loops) {
      auto num = [](const nlohmann::json& v) { return v.is_null() ? std::string("-") : fmt::format("{:.4g}", v.get<double>()); };
      fmt::print("{:>10} {:>14} {:>12} {:>14} {:>12} {:>12.4g} {:>9.3g}-{:<5.3g} {:>5.1f} deg\n", l["break_at"].get<std::string>(),
                 num(l["gain_margin_db"]), num(l["gain_margin_freq_hz"]), num(l["phase_margin_deg"]),
                 num(l["phase_margin_freq_hz"]), l["disk_margin"]["alpha"].get<double>(),
                 l["disk_margin"]["gain_factors"][0].get<double>(),
                 l["disk_margin"]["gain_factors"][1].is_null() ? INFINITY : l["disk_margin"]["gain_factors"][1].get<double>(),
                 l["disk_margin"]["phase_deg"].get<double>());
    }
  }
  for (const auto& wn : warnings) fmt::print("warning: {}\n", wn);
  if (!plot_note.empty() && !a.no_plots) fmt::print("figures: {}\n", plot_note);
  fmt::print("results: {}\n", out_path.string());
}

}  // namespace

void add_linearize_command(CLI::App& app, int& exit_code) {
  auto a = std::make_shared<LinearizeArgs>();
  CLI::App* sub = app.add_subcommand(
      "linearize", "The arm's linear model (continuous and ZOH-sampled) with poles, zeros, PBH tests, Bode and loop margins");
  sub->add_option("problem", a->problem, "Problem YAML file")->required();
  add_set_option(sub, a->sets);
  sub->add_option("--q", a->q, "Configuration q to linearise at (nq values; zero deflections; default 0)")->delimiter(',');
  sub->add_option("--outputs", a->outputs,
                  "Outputs y = C x: theta1, theta2, dtheta1, dtheta2, tip_defl1, tip_defl2, strain1, strain2 "
                  "(default theta1,theta2,tip_defl1,tip_defl2)")
      ->delimiter(',');
  sub->add_option("--bode", a->bode, "Frequency responses INPUT:OUTPUT,... (default: every input with every output)")
      ->delimiter(',');
  sub->add_option("--points", a->points, "Frequencies of the Bode tables (default 400, log-spaced)")->check(decimal_integer(0, 1000000000));
  sub->add_option("--controller", a->controller,
                  "Also the sampled loop with this controller of the problem: closed-loop poles and the gain, phase and "
                  "disk margins broken at each plant input (linearised at the reference's start)");
  add_out_option(sub, a->out, "Run directory (default results/linearize-<name>-<UTC time>-<pid>)");
  sub->add_flag("--force", a->force, "Replace --out if it exists and is not empty (its contents are deleted)");
  sub->add_flag("--json", a->json, "Print summary.json instead of the tables");
  sub->add_flag("--no-plots", a->no_plots, "Do not draw the figures");
  sub->callback([a, &exit_code] { run_linearize(*a, exit_code); });
}

}  // namespace flexarm::cli
