#include "flexarm/linearize_job/frf_job.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "flexarm/core/error.hpp"
#include "flexarm/io/csv.hpp"
#include "flexarm/io/gnuplot.hpp"
#include "flexarm/io/json.hpp"
#include "flexarm/io/script_string.hpp"
#include "flexarm/io/versions.hpp"
#include "flexarm/linearize_job/linearize_job.hpp"

namespace flexarm {
namespace {

/// A pair is measured at a frequency with a coherence of at least 0.9 and 95 % bounds within ±20 %
/// (1.96 ε_ij <= 0.2, about ±1.7 dB); the ETFE has neither: every finite value counts.
constexpr double kCoherent = 0.9, kBoundWidth = 0.2;

bool measured(const FrfEstimate& e, size_t k, Eigen::Index i, Eigen::Index j) {
  if (!std::isfinite(e.H[k](i, j).real())) return false;
  if (e.segments <= 1) return true;
  return e.coherence(static_cast<Eigen::Index>(k), i) >= kCoherent && e.confidence_z * e.relative_error[k](i, j) <= kBoundWidth;
}

bool starts_with(const std::string& s, const std::string& p) { return s.rfind(p, 0) == 0; }

void check_columns(const std::vector<std::string>& header, const std::vector<std::string>& names, const char* option,
                   const std::string& log) {
  if (names.empty()) throw OptionError(option, ": give at least one column");
  for (const auto& n : names)
    if (std::find(header.begin(), header.end(), n) == header.end())
      throw OptionError(option, fmt::format(" '{}': no such column in {} (columns: {})", n, log, fmt::join(header, ", ")));
}

/// The model at the estimate's frequencies, or the reason there is none.
std::string model_response(const Problem& p, FrfReport& r, const Vec& q) {
  std::vector<int> in;
  for (const auto& c : r.inputs) {
    const std::string s = model_signal(c);
    if (s != "tau1" && s != "tau2")
      return fmt::format("input '{}' is not a joint torque (tau1, tau2): the model is the arm from its torques", c);
    in.push_back(s == "tau1" ? 0 : 1);
  }
  LinearizeOptions lo;
  lo.outputs.clear();
  for (const auto& c : r.outputs) {
    const std::string s = model_signal(c);
    const auto& known = linearize_output_names();
    if (s.empty() || std::find(known.begin(), known.end(), s) == known.end())
      return fmt::format("output '{}' is none of the model's signals ({} and their meas_ readings)", c, fmt::join(known, ", "));
    lo.outputs.push_back(s);
  }
  lo.q.assign(q.data(), q.data() + q.size());
  lo.points = 10;  // its own tables are not used
  const LinearizeReport lin = linearize_problem(p, lo);
  std::vector<int> out(lo.outputs.size());
  for (size_t i = 0; i < out.size(); ++i) out[i] = static_cast<int>(i);
  const bool at_hold = std::abs(r.dt - lin.T) <= 1e-9 * r.dt;
  const StateSpace sys = (at_hold ? lin.sampled : lin.continuous).subsystem(in, out);
  r.model_kind = at_hold ? fmt::format("ZOH at {} s", lin.T) : "continuous";
  if (!at_hold)
    r.warnings.push_back(fmt::format(
        "the log's sample time {} s is not the control period {} s: the estimate is compared with the continuous model "
        "(no hold){}",
        r.dt, lin.T,
        r.dt > lin.T ? "; a torque that changes every hold is not held between the logged samples — log at the control "
                       "period (simulation.output_period) for a faithful estimate"
                     : ""));
  for (double f : r.estimate.frequency_hz) r.model.push_back(frequency_response(sys, 2 * M_PI * f));
  r.q.assign(lin.q.data(), lin.q.data() + lin.q.size());
  return {};
}

struct PairStats {
  long measured{0};
  double f_lo{NAN}, f_hi{NAN};
  double median_dev_db{NAN}, max_dev_db{NAN}, f_max_dev{NAN};
};

PairStats pair_stats(const FrfReport& r, int i, int j) {
  PairStats s;
  std::vector<double> dev;
  const auto& e = r.estimate;
  for (size_t k = 0; k < e.frequency_hz.size(); ++k) {
    const Complex h = e.H[k](i, j);
    if (!measured(e, k, i, j)) continue;
    ++s.measured;
    const double f = e.frequency_hz[k];
    s.f_lo = std::isnan(s.f_lo) ? f : std::min(s.f_lo, f);
    s.f_hi = std::isnan(s.f_hi) ? f : std::max(s.f_hi, f);
    if (!r.model.empty()) {
      const double d = std::abs(magnitude_db(h) - magnitude_db(r.model[k](i, j)));
      dev.push_back(d);
      if (!(d <= s.max_dev_db)) {
        s.max_dev_db = d;
        s.f_max_dev = f;
      }
    }
  }
  if (!dev.empty()) {
    std::nth_element(dev.begin(), dev.begin() + static_cast<long>(dev.size() / 2), dev.end());
    s.median_dev_db = dev[dev.size() / 2];
  }
  return s;
}

std::string num(double v) { return std::isfinite(v) ? fmt::format("{:.10g}", v) : "nan"; }

}  // namespace

std::string model_signal(const std::string& c) {
  std::string s = starts_with(c, "meas_") ? c.substr(5) : c;
  if (starts_with(c, "meas_tip")) s = "tip_defl" + c.substr(8);
  static const std::vector<std::string> known = {"tau1",     "tau2",     "theta1",    "theta2",   "dtheta1",
                                                 "dtheta2",  "tip_defl1", "tip_defl2", "strain1", "strain2"};
  return std::find(known.begin(), known.end(), s) != known.end() ? s : std::string();
}

FrfReport run_frf(const std::string& log, const FrfJobOptions& o, const Problem* problem) {
  FrfReport r;
  r.log = log;
  r.inputs = o.inputs;
  r.outputs = o.outputs;
  const auto header = read_csv_header(log);
  check_columns(header, o.inputs, "inputs", log);
  check_columns(header, o.outputs, "outputs", log);
  if (std::find(header.begin(), header.end(), "t") == header.end())
    throw InputError(fmt::format("{}: no time column 't' (columns: {})", log, fmt::join(header, ", ")));
  std::vector<std::string> names{"t"};  // each column read once
  auto index = [&](const std::string& n) {
    const auto it = std::find(names.begin(), names.end(), n);
    if (it != names.end()) return static_cast<Eigen::Index>(it - names.begin());
    names.push_back(n);
    return static_cast<Eigen::Index>(names.size() - 1);
  };
  std::vector<Eigen::Index> in_col, out_col, joint_col;
  for (const auto& n : o.inputs) in_col.push_back(index(n));
  for (const auto& n : o.outputs) out_col.push_back(index(n));
  const bool has_joints = std::count(header.begin(), header.end(), "theta1") && std::count(header.begin(), header.end(), "theta2");
  if (has_joints) joint_col = {index("theta1"), index("theta2")};
  // The joint torques that are not inputs, read in the same pass (a warning if they move).
  std::vector<std::pair<std::string, Eigen::Index>> other_torques;
  for (const char* tau : {"tau1", "tau2"})
    if (std::count(header.begin(), header.end(), tau) && !std::count(o.inputs.begin(), o.inputs.end(), tau))
      other_torques.emplace_back(tau, index(tau));
  const Mat data = read_csv_columns(log, names);
  r.dt = uniform_sample_time(log, data.col(0));
  if (!(o.t_start >= 0) || !std::isfinite(o.t_start)) throw OptionError("t_start", fmt::format(" {}: must be >= 0", o.t_start));
  if (!(o.t_end >= 0) || !std::isfinite(o.t_end)) throw OptionError("t_end", fmt::format(" {}: must be >= 0 (0: the end)", o.t_end));
  std::vector<Eigen::Index> rows;
  for (Eigen::Index k = 0; k < data.rows(); ++k)
    if (data(k, 0) >= o.t_start - 1e-9 * r.dt && (o.t_end == 0 || data(k, 0) <= o.t_end + 1e-9 * r.dt)) rows.push_back(k);
  r.samples = static_cast<long>(rows.size());
  const auto nu = static_cast<Eigen::Index>(o.inputs.size()), ny = static_cast<Eigen::Index>(o.outputs.size());
  Mat U(r.samples, nu), Y(r.samples, ny);
  for (size_t k = 0; k < rows.size(); ++k) {
    const auto kk = static_cast<Eigen::Index>(k);
    for (Eigen::Index j = 0; j < nu; ++j) U(kk, j) = data(rows[k], in_col[static_cast<size_t>(j)]);
    for (Eigen::Index i = 0; i < ny; ++i) Y(kk, i) = data(rows[k], out_col[static_cast<size_t>(i)]);
  }
  if (auto why = o.frf.invalid_reason(r.samples, static_cast<int>(nu)); !why.empty()) {
    const std::string key = why.substr(0, why.find(':'));
    throw OptionError(key, fmt::format(" (t = {} .. {} s of {}){}", o.t_start, o.t_end > 0 ? o.t_end : data(data.rows() - 1, 0),
                                       log, why.substr(why.find(':'))));
  }
  r.estimate = estimate_frf(U, Y, r.dt, o.frf);
  // A joint torque that moves in the log but is not an input is an input the estimate leaves out: in a
  // closed loop it is a feedback correlated with the inputs, and the estimate is not the arm's G.
  for (const auto& [tau, c] : other_torques) {
    const auto col = data.col(c);
    if (col.rows() > 1 && col.maxCoeff() - col.minCoeff() > 1e-9 * std::max(1.0, col.cwiseAbs().maxCoeff()))
      r.warnings.push_back(fmt::format(
          "{} varies in the log but is not an input: the estimate from {} is the arm's response only where {} is "
          "uncorrelated with the inputs (in a closed loop it is feedback: excite it too and add it to --inputs)",
          tau, fmt::join(o.inputs, ", "), tau));
  }
  if (problem) {
    Vec q = Vec::Zero(2);
    if (!o.q.empty()) {
      q = Eigen::Map<const Vec>(o.q.data(), static_cast<Eigen::Index>(o.q.size()));
    } else if (has_joints) {
      for (size_t k = 0; k < rows.size(); ++k) q += Vec2(data(rows[k], joint_col[0]), data(rows[k], joint_col[1]));
      q /= static_cast<double>(rows.size());
    }
    if (auto why = model_response(*problem, r, q); !why.empty()) r.warnings.push_back("no model: " + why);
  }
  // The status: every pair measured somewhere.
  const auto& e = r.estimate;
  const bool excited = std::any_of(e.H.begin(), e.H.end(), [](const CMat& h) { return h.real().array().isFinite().any(); });
  if (!excited) {
    r.status = "not_excited";
    r.message = "the inputs excite no frequency of the record (S_uu is singular at every frequency): add an excitation";
    return r;
  }
  if (o.frf.method == FrfMethod::kWelch)
    for (Eigen::Index i = 0; i < ny; ++i)
      for (Eigen::Index j = 0; j < nu; ++j)
        if (pair_stats(r, static_cast<int>(i), static_cast<int>(j)).measured == 0 && r.ok()) {
          r.status = "not_measured";
          r.message = fmt::format("{} -> {}: no frequency with coherence >= {} and 95 % bounds within +-{:g} % (noise, or "
                                  "an input that barely reaches this output): the estimate is not a measurement",
                                  o.inputs[static_cast<size_t>(j)], o.outputs[static_cast<size_t>(i)], kCoherent,
                                  100 * kBoundWidth);
        }
  return r;
}

std::string frf_csv(const FrfReport& r) {
  const bool model = !r.model.empty();
  std::string out = "input,output,frequency_hz,magnitude_db,phase_deg,coherence,magnitude_db_low,magnitude_db_high,phase_error_deg";
  out += model ? ",model_magnitude_db,model_phase_deg\n" : "\n";
  const auto& e = r.estimate;
  const double z = e.confidence_z;
  for (size_t j = 0; j < r.inputs.size(); ++j)
    for (size_t i = 0; i < r.outputs.size(); ++i)
      for (size_t k = 0; k < e.frequency_hz.size(); ++k) {
        const auto ii = static_cast<Eigen::Index>(i), kk = static_cast<Eigen::Index>(k);
        const Complex h = e.H[k](ii, static_cast<Eigen::Index>(j));
        const double eps = e.relative_error[k](ii, static_cast<Eigen::Index>(j)), mag = std::abs(h);
        // Bounds where the first-order error formula holds (z eps < 0.5); beyond, the estimate is noise.
        const bool bounded = z * eps < 0.5;
        out += fmt::format("{},{},{},{},{},{},{},{},{}", r.inputs[j], r.outputs[i], num(e.frequency_hz[k]), num(magnitude_db(h)),
                           num(phase_deg(h)), num(e.coherence(kk, ii)), num(bounded ? magnitude_db(mag * (1 - z * eps)) : NAN),
                           num(bounded ? magnitude_db(mag * (1 + z * eps)) : NAN), num(bounded ? z * eps * 180.0 / M_PI : NAN));
        if (model) {
          const Complex g = r.model[k](ii, static_cast<Eigen::Index>(j));
          out += fmt::format(",{},{}", num(magnitude_db(g)), num(phase_deg(g)));
        }
        out += "\n";
      }
  return out;
}

namespace {

nlohmann::json summary(const FrfReport& r, const Problem* p) {
  nlohmann::json j;
  put_status(j, Status{r.status, r.ok() ? std::string() : r.message});
  j["log"] = r.log;
  j["sample_time"] = r.dt;
  j["samples"] = r.samples;
  j["method"] = r.estimate.segments > 1 ? "welch" : "etfe";
  j["segment"] = r.estimate.segment;
  j["segments"] = r.estimate.segments;
  j["inputs"] = r.inputs;
  j["outputs"] = r.outputs;
  if (p) j["problem"] = p->source;
  if (!r.model.empty()) {
    j["model"] = r.model_kind;
    j["q"] = r.q;
  }
  nlohmann::json pairs = nlohmann::json::array();
  for (size_t jj = 0; jj < r.inputs.size(); ++jj)
    for (size_t i = 0; i < r.outputs.size(); ++i) {
      const PairStats s = pair_stats(r, static_cast<int>(i), static_cast<int>(jj));
      auto opt = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); };
      pairs.push_back({{"input", r.inputs[jj]},
                       {"output", r.outputs[i]},
                       {"measured_frequencies", s.measured},
                       {"measured_from_hz", opt(s.f_lo)},
                       {"measured_to_hz", opt(s.f_hi)},
                       {"model_median_deviation_db", opt(s.median_dev_db)},
                       {"model_max_deviation_db", opt(s.max_dev_db)},
                       {"model_max_deviation_at_hz", opt(s.f_max_dev)}});
    }
  j["pairs"] = pairs;
  j["warnings"] = r.warnings;
  return j;
}

std::string figure_script(const FrfReport& r, size_t j, size_t i, const std::string& png) {
  const std::string sel = fmt::format("(strcol(1) eq {} && strcol(2) eq {})", script_string(r.inputs[j]),
                                      script_string(r.outputs[i]));
  std::string s = gnuplot_header(png, 1000, 900);
  s += "set multiplot layout 3,1 title " +
       script_string(fmt::format("{} -> {} from {} ({} segments of {} samples)", r.inputs[j], r.outputs[i], r.log,
                                 r.estimate.segments, r.estimate.segment)) +
       "\nset logscale x\nset key outside right\n";
  s += "set ylabel 'magnitude [dB]'\n";
  s += fmt::format("plot '../frf.csv' using 3:({0} ? $7 : NaN):({0} ? $8 : NaN) with filledcurves lc rgb '#c8d8f0' "
                   "title '95 % bounds', '' using 3:({0} ? $4 : NaN) with lines lw 1.5 lc rgb '#1f4e9c' title 'estimate'",
                   sel);
  if (!r.model.empty()) s += fmt::format(", '' using 3:({} ? $10 : NaN) with lines lw 1.5 dt 2 lc rgb '#c0392b' title 'model'", sel);
  s += "\nset ylabel 'phase [deg]'\nset yrange [-180:180]\nset ytics 90\n";
  s += fmt::format("plot '../frf.csv' using 3:({} ? $5 : NaN) with points pt 7 ps 0.3 lc rgb '#1f4e9c' title 'estimate'", sel);
  if (!r.model.empty()) s += fmt::format(", '' using 3:({} ? $11 : NaN) with points pt 7 ps 0.3 lc rgb '#c0392b' title 'model'", sel);
  s += "\nset ylabel 'coherence [-]'\nset yrange [0:1.05]\nset ytics auto\nset xlabel 'frequency [Hz]'\n";
  s += fmt::format("plot '../frf.csv' using 3:({} ? $6 : NaN) with lines lc rgb '#1f4e9c' title 'coherence'\n", sel);
  return s + "unset multiplot\n";
}

}  // namespace

nlohmann::json write_frf_files(const StagedDirectory& dir, const FrfReport& r, const Problem* p, bool plots) {
  write_file_atomic(dir.path() / "frf.csv", frf_csv(r));
  write_file_atomic(dir.path() / "versions.json", versions_json());
  if (p) write_file_atomic(dir.path() / "problem.resolved.yaml", to_yaml(*p));
  nlohmann::json j = summary(r, p);
  if (plots) {
    std::filesystem::create_directories(dir.path() / "plots");
    nlohmann::json figures = nlohmann::json::array();
    std::string note;
    for (size_t jj = 0; jj < r.inputs.size() && note.empty(); ++jj)
      for (size_t i = 0; i < r.outputs.size() && note.empty(); ++i) {
        const std::string png = fmt::format("frf_{}_{}.png", r.inputs[jj], r.outputs[i]);
        const std::string script = figure_script(r, jj, i, png);
        note = run_gnuplot(dir.path() / "plots", fmt::format("frf_{}_{}", r.inputs[jj], r.outputs[i]), script);
        if (note.empty()) {
          require_figures(script_outputs(script, dir.path() / "plots"), dir.path() / "plots" / "gnuplot.log");
          figures.push_back("plots/" + png);
        }
      }
    j["figures"] = note.empty() ? figures : nlohmann::json(note);
  } else {
    j["figures"] = "skipped (--no-plots)";
  }
  write_file_atomic(dir.path() / "summary.json", j.dump(2) + "\n");
  return j;
}

std::string frf_summary_text(const FrfReport& r) {
  std::string s = fmt::format("frf {}: {} samples at {} s, {} segment(s) of {} samples ({:.4g} Hz resolution){}\n", r.log,
                              r.samples, r.dt, r.estimate.segments, r.estimate.segment,
                              1.0 / (static_cast<double>(r.estimate.segment) * r.dt),
                              r.model.empty() ? "" : fmt::format("; model: {} at q = [{:.4g}]", r.model_kind, fmt::join(r.q, ", ")));
  s += fmt::format("  {:<10} {:<14} {:>10} {:>22} {:>16} {:>20}\n", "input", "output", "measured", "band [Hz]",
                   "model median dB", "model max dB (at Hz)");
  for (size_t j = 0; j < r.inputs.size(); ++j)
    for (size_t i = 0; i < r.outputs.size(); ++i) {
      const PairStats st = pair_stats(r, static_cast<int>(i), static_cast<int>(j));
      s += fmt::format("  {:<10} {:<14} {:>10} {:>22} {:>16} {:>20}\n", r.inputs[j], r.outputs[i],
                       fmt::format("{}/{}", st.measured, r.estimate.frequency_hz.size()),
                       st.measured ? fmt::format("{:.3g} .. {:.4g}", st.f_lo, st.f_hi) : std::string("-"),
                       std::isfinite(st.median_dev_db) ? fmt::format("{:.2f}", st.median_dev_db) : std::string("-"),
                       std::isfinite(st.max_dev_db) ? fmt::format("{:.2f} ({:.3g})", st.max_dev_db, st.f_max_dev)
                                                    : std::string("-"));
    }
  s += fmt::format("  (measured: coherence >= {} and 95 % bounds within +-{:g} %; the model's deviation |dB| over those "
                   "frequencies)\n",
                   kCoherent, 100 * kBoundWidth);
  for (const auto& w : r.warnings) s += "warning: " + w + "\n";
  if (!r.ok()) s += fmt::format("status {}: {}\n", r.status, r.message);
  return s;
}

}  // namespace flexarm
