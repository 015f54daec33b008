#include "flexarm/linearize_job/linearize_output.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "flexarm/io/csv.hpp"
#include "flexarm/io/gnuplot.hpp"
#include "flexarm/io/json.hpp"
#include "flexarm/io/script_string.hpp"
#include "flexarm/io/versions.hpp"

namespace flexarm {
namespace {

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
                 const std::vector<const std::vector<Complex>*>& curves) {
  Table t;
  t.columns = {"freq_hz"};
  for (const auto& n : names) {
    t.columns.push_back("mag_db_" + n);
    t.columns.push_back("phase_deg_" + n);
  }
  std::vector<std::vector<double>> phase;
  for (const auto* c : curves) phase.push_back(unwrapped_phase(*c));
  for (size_t k = 0; k < w.size(); ++k) {
    std::vector<double> row = {w[k] / (2 * M_PI)};
    for (size_t c = 0; c < curves.size(); ++c) {
      row.push_back(decibels(std::abs((*curves[c])[k])));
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

std::vector<double> q_values(const LinearizeReport& r) { return {r.q.data(), r.q.data() + r.q.size()}; }

/// A continuous root as s [rad/s] with its sign ("-154.9", "+22.2i", "-3.2+22.2i", "0"), "(RHP)" in the
/// right half plane (a zero there: non-minimum phase). Parts below 1e-10 of |s| (or of 1) are zero.
std::string signed_root(const Root& x) {
  const double tiny = 1e-10 * std::max(1.0, std::abs(x.value));
  const double re = std::abs(x.value.real()) <= tiny ? 0.0 : x.value.real();
  const double im = std::abs(x.value.imag()) <= tiny ? 0.0 : x.value.imag();
  const char* rhp = re > 0 ? " (RHP)" : "";
  if (re == 0.0 && im == 0.0) return "0";
  if (im == 0.0) return fmt::format("{:+.6g}{}", re, rhp);
  if (re == 0.0) return fmt::format("{:+.6g}i", im);
  return fmt::format("{:+.6g}{:+.6g}i{}", re, im, rhp);
}

nlohmann::json mimo_json(const MimoMargin& m) {
  return {{"disk_alpha", m.alpha},
          {"disk_freq_hz", m.omega / (2 * M_PI)},
          {"disk_gain_factors", {m.gain_low, json_number(m.gain_high)}},
          {"disk_phase_deg", m.phase_deg},
          {"peak_sensitivity", json_number(m.peak_S)},
          {"peak_sensitivity_freq_hz", json_number(m.omega_S / (2 * M_PI))},
          {"peak_complementary_sensitivity", json_number(m.peak_T)},
          {"peak_complementary_sensitivity_freq_hz", json_number(m.omega_T / (2 * M_PI))}};
}

nlohmann::json loops_json(const std::vector<BrokenLoop>& loops) {
  nlohmann::json a = nlohmann::json::array();
  for (const BrokenLoop& b : loops) {
    nlohmann::json lj = margins_json(b.margins);
    lj["break_at"] = b.break_at;
    a.push_back(lj);
  }
  return a;
}

std::string linearised_how(const LinearizeReport& r) {
  return r.compensator_states > 0
             ? fmt::format("the controller's exact compensator from its readings ({}), {} states: the Kalman filter "
                           "and the gain in force at reset (simulation/sampled_loop.hpp)",
                           fmt::join(r.loop->compensator->names, ", "), r.compensator_states)
             : "torque map by central differences from the reset state: integral, adaptation, learning states frozen "
               "(simulation/sampled_loop.hpp)";
}

nlohmann::json controller_json(const LinearizeReport& r) {
  nlohmann::json j = {{"name", r.controller},
                      {"Kc", json_rows(r.loop->Kc)},
                      {"tau0", {r.loop->tau0(0), r.loop->tau0(1)}},
                      {"linearised", linearised_how(r)},
                      {"compensator_states", r.compensator_states},
                      {"closed_loop_poles", roots_json(r.closed_loop_poles)},
                      {"spectral_radius", r.spectral_radius},
                      {"loops", loops_json(r.loops)},
                      {"mimo_inputs", mimo_json(r.mimo_inputs)}};
  if (r.loop->compensator) {
    j["output_loops"] = loops_json(r.output_loops);
    j["mimo_outputs"] = mimo_json(r.mimo_outputs);
    const auto& c = *r.loop->compensator;
    j["compensator"] = {{"A", json_rows(c.A)}, {"B", json_rows(c.B)}, {"C", json_rows(c.C)}, {"D", json_rows(c.D)},
                        {"readings", c.names}, {"measurement", json_rows(c.measurement)}};
  }
  return j;
}

std::string octave_model(const Problem& p, const LinearizeReport& r) {
  const StateSpace &sys = r.continuous, &sampled = r.sampled;
  std::string m = fmt::format("% flexarm linearize of {}: x' = A x + B u, y = C x + D u at q = [{}]; Ad, Bd: ZOH at T = {} s\n"
                              "% In Octave/MATLAB: run('linear_model.m'); sys = ss(A, B, C, D); sysd = ss(Ad, Bd, C, D, T);\n",
                              octave_string(p.source), fmt::join(q_values(r), ", "), r.T);
  m += octave_matrix("A", sys.A) + octave_matrix("B", sys.B) + octave_matrix("C", sys.C) + octave_matrix("D", sys.D);
  m += octave_matrix("Ad", sampled.A) + octave_matrix("Bd", sampled.B) + fmt::format("T = {:.17g};\n", r.T);
  if (r.loop) m += octave_matrix("Kc", r.loop->Kc);
  return m + octave_names("state_names", sys.states) + octave_names("input_names", sys.inputs) +
         octave_names("output_names", sys.outputs);
}

/// bode.png, and loops.png with a controller; returns why a figure is missing ("" when drawn).
std::string draw(const std::filesystem::path& d, const Problem& p, const LinearizeReport& r) {
  std::filesystem::create_directories(d / "plots");
  // bode.csv: per pair the continuous magnitude and phase, then the sampled ones (4 columns a pair).
  std::vector<std::pair<std::string, int>> continuous, gains;
  for (size_t k = 0; k < r.pairs.size(); ++k) continuous.emplace_back(r.pair_names[k], static_cast<int>(2 + 4 * k));
  std::string note = run_gnuplot(d / "plots", "bode",
                                 bode_script("../bode.csv", "bode.png",
                                             fmt::format("{} linearised at q = [{}] (continuous)", p.name,
                                                         fmt::join(q_values(r), ", ")),
                                             continuous));
  for (size_t k = 0; k < r.loops.size(); ++k) gains.emplace_back("L_" + r.loops[k].break_at, static_cast<int>(2 + 2 * k));
  if (r.loop && note.empty())
    note = run_gnuplot(d / "plots", "loops",
                       bode_script("../loops.csv", "loops.png",
                                   fmt::format("{}: loop gains broken at each plant input (sampled, T = {} s)",
                                               r.controller, r.T),
                                   gains));
  return note;
}

}  // namespace

nlohmann::json linearize_summary(const Problem& p, const LinearizeReport& r) {
  const StateSpace& sys = r.continuous;
  nlohmann::json j;
  j["status"] = to_string(r.status);
  if (!r.ok()) j["status_message"] = r.message;
  j["problem"] = p.source;
  j["q"] = q_values(r);
  j["payload"] = {{"mass", r.payload.mass}, {"inertia", r.payload.inertia}};
  j["control_period"] = r.T;
  j["states"] = sys.states;
  j["inputs"] = sys.inputs;
  j["outputs"] = sys.outputs;
  j["poles"] = roots_json(r.poles);
  j["poles_sampled"] = roots_json(r.poles_sampled);
  nlohmann::json pb = nlohmann::json::array();
  for (const auto& t : r.pbh)
    pb.push_back({{"pole", complex_json(t.pole)},
                  {"controllability", t.controllability},
                  {"observability", t.observability},
                  {"controllable", t.controllability > kPbhTolerance},
                  {"observable", t.observability > kPbhTolerance}});
  j["pbh"] = pb;
  j["transmission_zeros"] = r.transmission_zeros ? roots_json(roots_of(*r.transmission_zeros, 0)) : nlohmann::json(nullptr);
  if (!r.transmission_zeros) j["transmission_zeros_note"] = "the system is not square (outputs != 2): see zeros per pair";
  nlohmann::json pz = nlohmann::json::object();
  for (size_t k = 0; k < r.pairs.size(); ++k) pz[r.pair_names[k]] = roots_json(roots_of(r.pair_zeros[k], 0));
  j["zeros_per_pair"] = pz;
  if (r.loop) j["controller"] = controller_json(r);
  j["warnings"] = r.warnings;
  return j;
}

nlohmann::json write_linearize_files(const StagedDirectory& dir, const Problem& p, const LinearizeReport& r, bool plots) {
  const auto& d = dir.path();
  const StateSpace &sys = r.continuous, &sampled = r.sampled;
  nlohmann::json lm;
  lm["continuous"] = {{"A", json_rows(sys.A)}, {"B", json_rows(sys.B)}, {"C", json_rows(sys.C)}, {"D", json_rows(sys.D)}};
  lm["sampled"] = {{"T", r.T}, {"A", json_rows(sampled.A)}, {"B", json_rows(sampled.B)}, {"C", json_rows(sampled.C)},
                   {"D", json_rows(sampled.D)}};
  lm["states"] = sys.states;
  lm["inputs"] = sys.inputs;
  lm["outputs"] = sys.outputs;
  if (r.loop) lm["controller_Kc"] = json_rows(r.loop->Kc);
  write_file_atomic(d / "linear_model.json", lm.dump(2) + "\n");
  write_file_atomic(d / "linear_model.m", octave_model(p, r));
  std::vector<std::string> names;
  std::vector<const std::vector<Complex>*> curves;
  for (size_t k = 0; k < r.pairs.size(); ++k) {
    names.push_back(r.pair_names[k]);
    names.push_back(r.pair_names[k] + "_zoh");
    curves.push_back(&r.response[k]);
    curves.push_back(&r.response_sampled[k]);
  }
  write_file_atomic(d / "bode.csv", to_csv(bode_table(r.omega, names, curves)));
  if (r.loop) {
    std::vector<std::string> loop_names;
    std::vector<const std::vector<Complex>*> loop_curves;
    for (const BrokenLoop& b : r.loops) {
      loop_names.push_back("L_" + b.break_at);
      loop_curves.push_back(&b.response);
    }
    write_file_atomic(d / "loops.csv", to_csv(bode_table(r.omega, loop_names, loop_curves)));
  }
  write_file_atomic(d / "problem.resolved.yaml", to_yaml(p));
  write_file_atomic(d / "versions.json", versions_json());
  nlohmann::json j = linearize_summary(p, r);
  const std::string note = plots ? draw(d, p, r) : std::string();
  if (!plots) {
    j["figures"] = "skipped (--no-plots)";
  } else if (!note.empty()) {
    j["figures"] = note;
  } else {
    j["figures"] = r.loop ? std::vector<std::string>{"plots/bode.png", "plots/loops.png"} : std::vector<std::string>{"plots/bode.png"};
  }
  write_file_atomic(d / "summary.json", j.dump(2) + "\n");
  return j;
}

std::string linearize_table(const Problem& p, const LinearizeReport& r) {
  const StateSpace& sys = r.continuous;
  std::string s = fmt::format("linearize {} at q = [{:.6g}], payload {} kg; {} states, inputs tau1, tau2, outputs {}\n\n",
                              printable(p.name), fmt::join(q_values(r), ", "), r.payload.mass, sys.nx(),
                              fmt::join(sys.outputs, ", "));
  s += fmt::format("{:>26} {:>11} {:>9} {:>10} {:>10}\n", "pole (continuous)", "freq [Hz]", "damping", "PBH ctrb", "PBH obsv");
  for (const Root& pole : r.poles) {
    const auto it = std::find_if(r.pbh.begin(), r.pbh.end(), [&](const PbhTest& t) { return t.pole == pole.value; });
    s += fmt::format("{:>12.6g} {:>+12.6g}i {:>11.5f} {:>9} {:>10.2e} {:>10.2e}\n", pole.value.real(), pole.value.imag(),
                     pole.freq_hz, std::isnan(pole.damping) ? std::string("rigid") : fmt::format("{:.4f}", pole.damping),
                     it->controllability, it->observability);
  }
  if (r.transmission_zeros) {
    s += fmt::format("\ntransmission zeros ({} -> {}) [rad/s]:", fmt::join(sys.inputs, ", "), fmt::join(sys.outputs, ", "));
    for (const Root& z : roots_of(*r.transmission_zeros, 0)) s += fmt::format(" {}", signed_root(z));
    s += "\n";
  }
  s += "zeros per input-output pair, s [rad/s]:\n";
  for (size_t k = 0; k < r.pairs.size(); ++k) {
    s += fmt::format("  {:<18}", r.pair_names[k]);
    const auto z = roots_of(r.pair_zeros[k], 0);
    if (z.empty()) s += " none";
    for (const Root& x : z) s += fmt::format(" {}", signed_root(x));
    s += "\n";
  }
  if (r.loop) {
    s += fmt::format("\n{} linearised ({}), sampled at {} s: spectral radius {:.9g} ({})\n", r.controller,
                     r.compensator_states > 0 ? fmt::format("through its Kalman filter: a {}-state compensator from {}",
                                                            r.compensator_states, fmt::join(r.loop->compensator->names, ", "))
                                              : std::string("Kc, states frozen"),
                     r.T, r.spectral_radius, r.ok() ? "stable" : "UNSTABLE");
    s += fmt::format("{:>10} {:>14} {:>12} {:>14} {:>12} {:>12} {:>20}\n", "break at", "gain margin dB", "at [Hz]",
                     "phase margin", "at [Hz]", "disk alpha", "disk gain / phase");
    auto num = [](const std::optional<double>& v) { return v ? fmt::format("{:.4g}", *v) : std::string("-"); };
    std::vector<BrokenLoop> all = r.loops;
    all.insert(all.end(), r.output_loops.begin(), r.output_loops.end());
    for (const BrokenLoop& b : all) {
      const LoopMargins& m = b.margins;
      std::optional<double> gm, gf, pm, pf;
      if (m.gain_margin && std::isfinite(decibels(m.gain_margin->margin))) gm = decibels(m.gain_margin->margin);
      if (m.gain_margin) gf = m.gain_margin->omega / (2 * M_PI);
      if (m.phase_margin) pm = m.phase_margin->margin, pf = m.phase_margin->omega / (2 * M_PI);
      s += fmt::format("{:>10} {:>14} {:>12} {:>14} {:>12} {:>12.4g} {:>9.3g}-{:<5.3g} {:>5.1f} deg\n", b.break_at, num(gm),
                       num(gf), num(pm), num(pf), m.disk_alpha, m.disk_gain_low,
                       std::isfinite(m.disk_gain_high) ? m.disk_gain_high : INFINITY, m.disk_phase_deg);
    }
    auto mimo = [&](const char* where, const MimoMargin& m) {
      s += fmt::format("  MIMO at the {:<7} disk alpha {:.4g} (every channel at once: gain {:.3g}-{:.3g}, phase {:.1f} deg; at "
                       "{:.4g} Hz), |S| peak {:.4g} at {:.4g} Hz, |T| peak {:.4g} at {:.4g} Hz\n",
                       where, m.alpha, m.gain_low, m.gain_high, m.phase_deg, m.omega / (2 * M_PI), m.peak_S,
                       m.omega_S / (2 * M_PI), m.peak_T, m.omega_T / (2 * M_PI));
    };
    mimo("inputs:", r.mimo_inputs);
    if (r.loop->compensator) mimo("outputs:", r.mimo_outputs);
  }
  for (const auto& w : r.warnings) s += fmt::format("warning: {}\n", w);
  return s;
}

}  // namespace flexarm
