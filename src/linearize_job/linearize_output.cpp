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

/// Phase [deg] along a frequency grid, unwrapped (continuous across ±180°). A jump of 180° (an undamped
/// resonance or anti-resonance between two grid points) is ambiguous: it is taken as the limit of light
/// damping, −180° through a resonance (the magnitude peaks there) and +180° through an anti-resonance
/// (it dips; a zero in the right half plane would turn the other way, which the magnitude cannot tell).
std::vector<double> unwrapped_phase(const std::vector<Complex>& g) {
  std::vector<double> p(g.size());
  double offset = 0.0;
  auto mag = [&](size_t k) { return std::abs(g[std::min(k, g.size() - 1)]); };
  for (size_t k = 0; k < g.size(); ++k) {
    double a = std::arg(g[k]) * 180.0 / M_PI;
    if (k > 0) {
      while (a + offset - p[k - 1] > 180.0) offset -= 360.0;
      while (a + offset - p[k - 1] < -180.0) offset += 360.0;
      const double jump = a + offset - p[k - 1];
      if (std::abs(std::abs(jump) - 180.0) < 5.0) {
        const bool peak = mag(k - 1) + mag(k) > mag(k >= 2 ? k - 2 : 0) + mag(k + 1);
        if (peak && jump > 0) offset -= 360.0;
        if (!peak && jump < 0) offset += 360.0;
      }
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

/// The unit of an output name (theta1 -> rad, strain2 -> 1/m, ...).
std::string unit_of(const std::string& output) {
  if (output.rfind("dtheta", 0) == 0) return "rad/s";
  if (output.rfind("theta", 0) == 0) return "rad";
  if (output.rfind("tip", 0) == 0) return "m";
  if (output.rfind("strain", 0) == 0) return "1/m";
  return "-";
}

/// One panel pair (magnitude | phase) per curve: {title, magnitude column; the phase is the next column;
/// a second curve (the ZOH model) drawn dashed when its column is > 0}.
struct BodeCurve {
  std::string title;
  int column{0}, zoh_column{0};
  std::string magnitude_unit;
};
std::string bode_script(const std::string& data, const std::string& png, const std::string& title,
                        const std::vector<BodeCurve>& curves) {
  const int rows = static_cast<int>(curves.size());
  std::string s = fmt::format(
      "set terminal pngcairo size 1300,{} noenhanced\nset output {}\nset datafile separator ','\n"
      "set multiplot layout {},2 title {}\nset logscale x\nset grid\nset key top right\n"
      "set format x '%g'\n",
      std::max(420, 230 * rows), script_string(png), rows, script_string(title));
  for (size_t c = 0; c < curves.size(); ++c) {
    const auto& b = curves[c];
    const bool last = c + 1 == curves.size();
    s += fmt::format("set title {}\nset ylabel {}\n{}", script_string(b.title),
                     script_string("|G| [dB " + b.magnitude_unit + "]"), last ? "set xlabel 'frequency [Hz]'\n" : "unset xlabel\n");
    s += fmt::format("plot {} skip 1 using 1:{} with lines lw 1.5 title 'continuous'", script_string(data), b.column);
    if (b.zoh_column > 0) s += fmt::format(", '' skip 1 using 1:{} with lines dt 2 title 'ZOH'", b.zoh_column);
    s += "\nset ylabel 'phase [deg] (unwrapped)'\n";
    s += fmt::format("plot {} skip 1 using 1:{} with lines lw 1.5 title 'continuous'", script_string(data), b.column + 1);
    if (b.zoh_column > 0) s += fmt::format(", '' skip 1 using 1:{} with lines dt 2 title 'ZOH'", b.zoh_column + 1);
    s += "\n";
  }
  return s + "unset multiplot\n";
}

/// The Nyquist curves of the broken loops (columns of loops.csv), near the critical point -1.
std::string nyquist_script(const std::string& png, const std::string& title, const std::vector<BodeCurve>& loops) {
  std::string s = fmt::format(
      "set terminal pngcairo size 900,850 noenhanced\nset output {}\nset datafile separator ','\nset title {}\n"
      "set grid\nset size ratio -1\nset xrange [-3:2]\nset yrange [-2.5:2.5]\nset key outside right\n"
      "set xlabel 'Re L(e^{{jwT}})'\nset ylabel 'Im L(e^{{jwT}})'\nset parametric\nset trange [0:2*pi]\n"
      "set object 1 circle at -1,0 size 0.04 fc rgb 'red' fs solid front\nplot cos(t), sin(t) lc rgb 'gray' dt 3 title 'unit circle'",
      script_string(png), script_string(title));
  for (const auto& l : loops)
    s += fmt::format(", '../loops.csv' skip 1 using (10**(${0}/20)*cos(${1}*pi/180)):(10**(${0}/20)*sin(${1}*pi/180)) "
                     "with lines lw 1.5 title {2}",
                     l.column, l.column + 1, script_string(l.title));
  return s + "\n";
}

/// Panels of a table (t, then one column per pair): one per pair, in a grid of outputs x inputs.
std::string response_script(const std::string& data, const std::string& png, const std::string& title,
                             const LinearizeReport& r, const std::string& input_unit) {
  const int ny = r.continuous.ny(), nu = r.continuous.nu();
  std::string s = fmt::format(
      "set terminal pngcairo size {},{} noenhanced\nset output {}\nset datafile separator ','\n"
      "set multiplot layout {},{} title {}\nset grid\nunset key\nset xlabel 't [s]'\n",
      std::max(900, 550 * nu), std::max(400, 260 * ny), script_string(png), ny, nu, script_string(title));
  for (int i = 0; i < ny; ++i)
    for (int j = 0; j < nu; ++j) {
      int col = -1;
      for (size_t k = 0; k < r.pairs.size(); ++k)
        if (r.pairs[k].first == j && r.pairs[k].second == i) col = static_cast<int>(k) + 2;
      const std::string out = r.continuous.outputs[static_cast<size_t>(i)], in = r.continuous.inputs[static_cast<size_t>(j)];
      s += fmt::format("set title {}\nset ylabel {}\n", script_string(in + " -> " + out),
                       script_string(out + " [" + unit_of(out) + "] per " + input_unit));
      s += col > 0 ? fmt::format("plot {} skip 1 using 1:{} with lines lw 1.5\n", script_string(data), col)
                   : "set multiplot next\n";
    }
  return s + "unset multiplot\n";
}

/// The singular values of the plant and the sensitivities (columns of sigma.csv).
std::string sigma_script(const std::string& png, const std::string& title, const std::vector<std::string>& columns) {
  std::string s = fmt::format(
      "set terminal pngcairo size 1000,600 noenhanced\nset output {}\nset datafile separator ','\nset title {}\n"
      "set logscale x\nset grid\nset key outside right\nset format x '%g'\nset xlabel 'frequency [Hz]'\n"
      "set ylabel 'singular value [dB]'\nplot ",
      script_string(png), script_string(title));
  for (size_t c = 1; c < columns.size(); ++c)
    s += fmt::format("{}'../sigma.csv' skip 1 using 1:{} with lines lw 1.5 title {}", c > 1 ? ", " : "", c + 1,
                     script_string(columns[c]));
  return s + "\n";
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
             ? fmt::format("the controller's exact compensator from its readings ({}), {} states (the Kalman filter "
                           "with the gain in force at reset, or a statespace law; simulation/sampled_loop.hpp)",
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

std::vector<std::string> sigma_columns(const LinearizeReport& r) {
  std::vector<std::string> c = {"freq_hz"};
  const size_t n = r.plant_sigma.empty() ? 0 : r.plant_sigma.front().size();
  for (size_t i = 0; i < n; ++i) c.push_back(fmt::format("plant_sigma{}_db", i + 1));
  if (!r.sigma_S_in.empty()) c.insert(c.end(), {"S_in_db", "T_in_db"});
  if (!r.sigma_S_out.empty()) c.insert(c.end(), {"S_out_db", "T_out_db"});
  return c;
}

/// sigma.csv: the plant's singular values and the loop's sensitivity peaks per frequency [dB].
Table sigma_table(const LinearizeReport& r) {
  Table t;
  t.columns = sigma_columns(r);
  for (size_t k = 0; k < r.omega.size(); ++k) {
    std::vector<double> row = {r.omega[k] / (2 * M_PI)};
    for (const double v : r.plant_sigma[k]) row.push_back(decibels(v));
    if (!r.sigma_S_in.empty()) row.insert(row.end(), {decibels(r.sigma_S_in[k]), decibels(r.sigma_T_in[k])});
    if (!r.sigma_S_out.empty()) row.insert(row.end(), {decibels(r.sigma_S_out[k]), decibels(r.sigma_T_out[k])});
    t.rows.push_back(row);
  }
  return t;
}

/// The figures; returns why one is missing ("" when every one is drawn).
std::string draw(const std::filesystem::path& d, const Problem& p, const LinearizeReport& r) {
  std::filesystem::create_directories(d / "plots");
  // bode.csv: per pair the continuous magnitude and phase, then the sampled ones (4 columns a pair).
  std::vector<BodeCurve> pairs, loops;
  for (size_t k = 0; k < r.pairs.size(); ++k) {
    const std::string out = r.continuous.outputs[static_cast<size_t>(r.pairs[k].second)];
    pairs.push_back({r.continuous.inputs[static_cast<size_t>(r.pairs[k].first)] + " -> " + out, static_cast<int>(2 + 4 * k),
                     static_cast<int>(4 + 4 * k), unit_of(out) + "/(N m)"});
  }
  const std::string where = fmt::format("{} linearised at q = [{:.4g}]", p.name, fmt::join(q_values(r), ", "));
  std::vector<std::pair<std::string, std::string>> scripts = {
      {"bode", bode_script("../bode.csv", "bode.png", where + ": one panel per input-output pair", pairs)},
      {"sigma", sigma_script("sigma.png", where + (r.loop ? ": plant singular values, sensitivities of the loop with " + r.controller : ": plant singular values"),
                             sigma_columns(r))},
      {"step", response_script("../step.csv", "step.png",
                               where + (r.loop ? ": closed loop with " + r.controller + ", unit torque step at each input"
                                               : ": open loop, unit torque step at each input (rigid modes drift)"),
                               r, "N m")},
      {"impulse", response_script("../impulse.csv", "impulse.png",
                                  where + (r.loop ? ": closed loop with " + r.controller + ", unit torque impulse (1 N m s)"
                                                  : ": open loop, unit torque impulse (1 N m s)"),
                                  r, "N m s")}};
  if (r.loop) {
    size_t k = 0;
    for (const auto* v : {&r.loops, &r.output_loops})
      for (const BrokenLoop& b : *v) loops.push_back({"L at " + b.break_at, static_cast<int>(2 + 2 * k++), 0, "-"});
    const std::string title = fmt::format("{}: the loop broken at each plant input{} (sampled, T = {} s)", r.controller,
                                          r.output_loops.empty() ? "" : " and each reading", r.T);
    scripts.emplace_back("loops", bode_script("../loops.csv", "loops.png", title, loops));
    scripts.emplace_back("nyquist", nyquist_script("nyquist.png", title, loops));
  }
  for (const auto& [name, script] : scripts)
    if (auto note = run_gnuplot(d / "plots", name, script); !note.empty()) return note;
  return {};
}

}  // namespace

nlohmann::json linearize_summary(const Problem& p, const LinearizeReport& r) {
  const StateSpace& sys = r.continuous;
  nlohmann::json j;
  put_status(j, status_of(r.status, r.ok() ? std::string() : r.message));
  if (!r.ok()) j["status_message"] = r.message;  // the earlier name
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
    for (const auto* v : {&r.loops, &r.output_loops})
      for (const BrokenLoop& b : *v) {
        loop_names.push_back("L_" + b.break_at);
        loop_curves.push_back(&b.response);
      }
    write_file_atomic(d / "loops.csv", to_csv(bode_table(r.omega, loop_names, loop_curves)));
  }
  write_file_atomic(d / "sigma.csv", to_csv(sigma_table(r)));
  write_file_atomic(d / "step.csv", to_csv(r.step));
  write_file_atomic(d / "impulse.csv", to_csv(r.impulse));
  write_file_atomic(d / "problem.resolved.yaml", to_yaml(p));
  write_file_atomic(d / "versions.json", versions_json());
  nlohmann::json j = linearize_summary(p, r);
  const std::string note = plots ? draw(d, p, r) : std::string();
  if (!plots) {
    j["figures"] = "skipped (--no-plots)";
  } else if (!note.empty()) {
    j["figures"] = note;
  } else {
    std::vector<std::string> figures = {"plots/bode.png", "plots/sigma.png", "plots/step.png", "plots/impulse.png"};
    if (r.loop) figures.insert(figures.end(), {"plots/loops.png", "plots/nyquist.png"});
    j["figures"] = figures;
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
                     r.compensator_states > 0 ? fmt::format("its exact compensator: {} states, from the readings {}",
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
