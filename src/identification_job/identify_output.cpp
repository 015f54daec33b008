#include "flexarm/identification_job/identify_output.hpp"

#include <cmath>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "flexarm/io/json.hpp"
#include "flexarm/io/gnuplot.hpp"
#include "flexarm/io/script_string.hpp"
#include "flexarm/schema/problem_keys.hpp"
#include "flexarm/schema/run_output.hpp"
#include "flexarm/io/versions.hpp"

namespace flexarm {
namespace {
std::string status_line(IdentifyStatus s, const std::string& message) {
  return message.empty() ? std::string(to_string(s)) : std::string(to_string(s)) + ": " + message;
}

nlohmann::json reasons_json(const std::vector<IdentifyReason>& reasons) {
  nlohmann::json a = nlohmann::json::array();
  for (const auto& r : reasons) a.push_back({{"status", to_string(r.status)}, {"message", r.message}});
  return a;
}

/// Every reason after the first (the status line names the first).
std::string more_reasons(const std::vector<IdentifyReason>& reasons) {
  std::string s;
  for (size_t i = 1; i < reasons.size(); ++i) s += fmt::format("  also {}: {}\n", to_string(reasons[i].status), reasons[i].message);
  return s;
}
}  // namespace
namespace {

namespace fs = std::filesystem;

nlohmann::json per_output(const ModalJob& job, const Vec& v) {
  nlohmann::json j;
  for (Eigen::Index i = 0; i < v.size(); ++i) j[job.outputs[static_cast<size_t>(i)]] = v(i);
  return j;
}


std::string freq_unit(const ModalJob& job) { return job.sample_time > 0 ? "Hz" : "cycles/sample"; }

}  // namespace

std::string write_validation(const fs::path& d, const std::vector<std::string>& outputs, const Vec& time, bool seconds,
                             const Mat& y, const Mat& yhat, const Vec& fit, const Vec& vaf, const std::string& title,
                             bool plots) {
  std::string csv = seconds ? "t" : "sample";
  for (const auto& o : outputs) csv += fmt::format(",{0},{0}_sim", o);
  csv += "\n";
  for (Eigen::Index t = 0; t < y.rows(); ++t) {
    csv += fmt::format("{:.10g}", time(t));
    for (Eigen::Index i = 0; i < y.cols(); ++i) csv += fmt::format(",{:.10g},{:.10g}", y(t, i), yhat(t, i));
    csv += "\n";
  }
  write_file_atomic(d / "validation.csv", csv);
  if (!plots) return {};
  std::filesystem::create_directories(d / "plots");
  const int p = static_cast<int>(outputs.size());
  std::string s = fmt::format(
      "set terminal pngcairo noenhanced size 1200,{} font 'Sans,9'\nset output 'validation.png'\n"
      "set datafile separator ','\nset grid\nset key outside right top\nset multiplot layout {},2 title {}\n",
      300 * p, p, script_string(fmt::format("Validation ({}): measured vs simulated, and the residual", title)));
  // The unit of an arm signal (a DaISy or other column: its own, unknown here).
  auto unit = [](const std::string& o) -> std::string {
    const std::string b = o.rfind("meas_", 0) == 0 ? o.substr(5) : o;
    if (b.rfind("dtheta", 0) == 0) return "rad/s";
    if (b.rfind("theta", 0) == 0) return "rad";
    if (b.rfind("tip", 0) == 0) return "m";
    if (b.rfind("strain", 0) == 0) return "1/m";
    return "the log's unit";
  };
  for (int i = 0; i < p; ++i) {
    const int c = 2 + 2 * i;
    const std::string& o = outputs[static_cast<size_t>(i)];
    s += fmt::format("set ylabel {}\n", script_string(o + " [" + unit(o) + "]"));
    s += fmt::format(
        "set title {0}\nset xlabel '{1}'\nplot '../validation.csv' every ::1 using 1:{2} with lines lw 1.5 title "
        "'measured', '' every ::1 using 1:{3} with lines lw 1.2 dt 2 title 'simulated'\n"
        "set title {4}\nplot '../validation.csv' every ::1 using 1:(${2} - ${3}) with lines lw 1 title 'measured - "
        "simulated'\n",
        script_string(fmt::format("{}: FIT {:.2f} %, VAF {:.3f} %", o, fit(i), vaf(i))), seconds ? "t [s]" : "sample",
        c, c + 1, script_string(o + ": residual"));
  }
  s += "unset multiplot\n";
  return run_gnuplot(d / "plots", "validation", s);
}

nlohmann::json modal_summary(const ModalJob& job, const ModalReport& r, const std::string& log_path) {
  nlohmann::json j;
  put_status(j, status_of(r.status, r.message));
  if (!r.message.empty()) j["status_message"] = r.message;  // the earlier name
  j["reasons"] = reasons_json(r.reasons);
  j["log"] = log_path;
  j["inputs"] = job.inputs;
  j["outputs"] = job.outputs;
  j["model"] = fmt::format("{} modes (state order {}), discrete time, stable by construction", job.modes, 2 * job.modes);
  j["protocol"] = r.protocol;
  if (job.detrend) {
    nlohmann::json um;
    for (size_t q = 0; q < job.inputs.size(); ++q) um[job.inputs[q]] = r.u_mean(static_cast<Eigen::Index>(q));
    j["detrend"] = {{"u_mean", um}, {"y_mean", per_output(job, r.y_mean)},
                    {"use", "the model maps u - u_mean to y - y_mean"}};
  }
  j["frequency_unit"] = freq_unit(job);
  if (job.sample_time <= 0) j["time"] = "normalised (no time column and no sample time dt): frequencies in cycles/sample";
  nlohmann::json params, freqs = nlohmann::json::array(), damp = nlohmann::json::array();
  for (size_t k = 0; k < r.modes.size(); ++k) {
    const auto& m = r.modes[k];
    params[fmt::format("mode{}.frequency", k + 1)] = {{"value", m.frequency}, {"sigma", json_number(m.frequency_sigma)}};
    params[fmt::format("mode{}.damping", k + 1)] = {{"value", m.damping}, {"sigma", json_number(m.damping_sigma)}};
    freqs.push_back(m.frequency);
    damp.push_back(m.damping);
  }
  const ModalLayout& L = r.layout;
  for (int i = 0; i < L.outputs; ++i)
    for (int q = 0; q < L.inputs; ++q) {
      const int idx = L.d_offset() + q * L.outputs + i;
      const double sd = r.fit.covariance.size() ? std::sqrt(std::max(0.0, r.fit.covariance(idx, idx))) : NAN;
      params[fmt::format("D[{}][{}]", job.outputs[static_cast<size_t>(i)], job.inputs[static_cast<size_t>(q)])] = {
          {"value", r.fit.theta(idx)}, {"sigma", json_number(sd)}};
    }
  j["parameters"] = params;
  j[job.sample_time > 0 ? "frequencies_hz" : "frequencies_per_sample"] = freqs;
  j["damping"] = damp;
  j["fit_percent"] = per_output(job, r.fit_validation);
  j["vaf_percent"] = per_output(job, r.vaf_validation);
  j["estimation_fit_percent"] = per_output(job, r.fit_estimation);
  j["subspace_fit_percent"] = per_output(job, r.subspace_fit_validation);
  j["sigma_residual"] = r.fit.sigma;
  j["uncertainty"] =
      "sigma = formal 1-sigma from Ceres' covariance scaled by the residual variance (delta method for frequency and "
      "damping): valid only for independent N(0, sigma^2) output errors; compare the split-record spread";
  if (!r.fit.covariance_note.empty()) j["covariance_note"] = r.fit.covariance_note;
  nlohmann::json halves = nlohmann::json::array();
  for (const auto& h : r.halves) {
    nlohmann::json hj = nlohmann::json::array();
    for (const auto& m : h) hj.push_back({{"frequency", m.frequency}, {"damping", m.damping}});
    halves.push_back(hj);
  }
  nlohmann::json split = {{"halves", halves}};
  if (r.halves.size() == 2) {
    nlohmann::json spread = nlohmann::json::array();
    for (size_t k = 0; k < r.modes.size(); ++k) {
      const double df = std::abs(r.halves[0][k].frequency - r.halves[1][k].frequency);
      const double dz = std::abs(r.halves[0][k].damping - r.halves[1][k].damping);
      spread.push_back({{"frequency", df},
                        {"damping", dz},
                        {"frequency_spread_over_sigma", json_number(df / r.modes[k].frequency_sigma)},
                        {"damping_spread_over_sigma", json_number(dz / r.modes[k].damping_sigma)}});
    }
    split["spread"] = spread;
  }
  split["protocol"] = r.estimation_pieces > 1
                          ? "each estimation piece (segment) fitted alone from the full fit (x0 refitted)"
                          : "each half of the estimation part fitted alone from the full fit (x0 refitted)";
  j["split_record"] = split;
  j["singular_values"] = std::vector<double>(r.singular_values.data(), r.singular_values.data() + r.singular_values.size());
  j["block_rows"] = r.block_rows;
  j["iterations"] = r.fit.iterations;
  j["ceres"] = r.fit.message;
  j["notes"] = r.notes;
  j["time_s"] = r.time_s;
  j["state_space"] = {{"A", json_rows(r.model.A)}, {"B", json_rows(r.model.B)}, {"C", json_rows(r.model.C)}, {"D", json_rows(r.model.D)}};
  return j;
}

std::string write_modal_files(const StagedDirectory& dir, const ModalJob& job, const ModalReport& r,
                              const std::string& log_path, bool plots) {
  const fs::path d = dir.path();
  write_file_atomic(d / "summary.json", modal_summary(job, r, log_path).dump(2) + "\n");
  write_file_atomic(d / "versions.json", versions_json());
  // model.yaml and job.yaml
  auto yaml_rows = [](const Mat& M) {
    std::string s = "[";
    for (Eigen::Index i = 0; i < M.rows(); ++i) {
      s += i ? ", [" : "[";
      for (Eigen::Index k = 0; k < M.cols(); ++k) s += fmt::format("{}{:.17g}", k ? ", " : "", M(i, k));
      s += "]";
    }
    return s + "]";
  };
  std::string model = fmt::format(
      "# Identified by flexarm identify --modal {} from {}\n# x(t+1) = A x(t) + B u(t), y(t) = C x(t) + D u(t); "
      "sample time {}\ntime_domain: discrete\nsample_time: {}\ninputs: {}\noutputs: {}\n",
      job.modes, printable(log_path), job.sample_time > 0 ? fmt::format("{} s", job.sample_time) : "normalised (1 sample)",
      job.sample_time > 0 ? job.sample_time : 1.0, yaml_list(job.inputs), yaml_list(job.outputs));
  model += "A: " + yaml_rows(r.model.A) + "\nB: " + yaml_rows(r.model.B) + "\nC: " + yaml_rows(r.model.C) +
           "\nD: " + yaml_rows(r.model.D) + "\nmodes:\n";
  for (const auto& m : r.modes)
    model += fmt::format("  - {{frequency: {:.10g}, frequency_sigma: {:.3g}, damping: {:.10g}, damping_sigma: {:.3g}}}\n",
                         m.frequency, m.frequency_sigma, m.damping, m.damping_sigma);
  model += fmt::format("frequency_unit: {}\n", freq_unit(job));
  if (job.detrend)
    model += fmt::format("# detrended: the model maps u - u_mean to y - y_mean\nu_mean: [{:.17g}]\ny_mean: [{:.17g}]\n",
                         fmt::join(r.u_mean, ", "), fmt::join(r.y_mean, ", "));
  write_file_atomic(d / "model.yaml", model);
  write_file_atomic(d / "job.yaml",
                    fmt::format("# Resolved options of this run\nlog: {}\ninputs: {}\noutputs: {}\nmodal: {}\n"
                                "split: {}\nsample_time: {}\nblock_rows: {}\ndetrend: {}\n",
                                yaml_string(log_path), yaml_list(job.inputs), yaml_list(job.outputs), job.modes,
                                job.split, job.sample_time, r.block_rows, job.detrend));
  Vec time(r.y_validation.rows());
  for (Eigen::Index t = 0; t < time.size(); ++t) {
    const auto k = static_cast<double>(r.validation_rows[static_cast<size_t>(t)]);
    time(t) = job.sample_time > 0 ? k * job.sample_time : k + 1.0;
  }
  return write_validation(d, job.outputs, time, job.sample_time > 0, r.y_validation, r.yhat_validation, r.fit_validation,
                          r.vaf_validation, r.protocol.substr(0, r.protocol.find(';')), plots);
}

std::string modal_table(const ModalJob& job, const ModalReport& r) {
  std::string s = fmt::format("{} modes, {} inputs, {} outputs: {}\n  {}\n", job.modes, job.inputs.size(),
                              job.outputs.size(), status_line(r.status, r.message), r.protocol);
  s += more_reasons(r.reasons);
  s += "  singular values:";
  for (Eigen::Index i = 0; i < std::min<Eigen::Index>(r.singular_values.size(), 2 * job.modes + 4); ++i)
    s += fmt::format(" {:.4g}{}", r.singular_values(i), i + 1 == 2 * job.modes ? " |" : "");
  s += fmt::format("\n\n  {:<6} {:>14} {:>11} {:>11} {:>11}   split halves (f, zeta)\n", "mode",
                   "f [" + std::string(job.sample_time > 0 ? "Hz" : "cyc/smp") + "]", "sigma", "zeta", "sigma");
  for (size_t k = 0; k < r.modes.size(); ++k) {
    const auto& m = r.modes[k];
    s += fmt::format("  {:<6} {:>14.6g} {:>11.2g} {:>11.4g} {:>11.2g}", k + 1, m.frequency, m.frequency_sigma,
                     m.damping, m.damping_sigma);
    for (const auto& h : r.halves) s += fmt::format("   ({:.5g}, {:.4g})", h[k].frequency, h[k].damping);
    s += "\n";
  }
  s += "\n  output         FIT %      VAF %   (validation; subspace FIT %, estimation FIT %)\n";
  for (size_t i = 0; i < job.outputs.size(); ++i)
    s += fmt::format("  {:<10} {:>9.3f} {:>10.4f}   ({:.3f}, {:.3f})\n", job.outputs[i],
                     r.fit_validation(static_cast<Eigen::Index>(i)), r.vaf_validation(static_cast<Eigen::Index>(i)),
                     r.subspace_fit_validation(static_cast<Eigen::Index>(i)), r.fit_estimation(static_cast<Eigen::Index>(i)));
  s += fmt::format("  residual sigma {:.4g}; {} Ceres iterations, {:.3f} s\n", r.fit.sigma, r.fit.iterations, r.time_s);
  for (const auto& n : r.notes) s += "  note: " + n + "\n";
  return s;
}

}  // namespace flexarm

namespace flexarm {

Problem identified_problem(const Problem& problem, const GreyBoxJob& job, const GreyBoxReport& r) {
  std::vector<std::pair<std::string, double>> set;
  bool payload = false;
  for (size_t i = 0; i < job.keys.size(); ++i) {
    set.emplace_back(job.keys[i], r.fit.values(static_cast<Eigen::Index>(i)));
    payload = payload || job.keys[i].rfind("plant.payload.", 0) == 0;
  }
  // The fit's payload is plant.payload (the log's, held over the record). A schedule step at t = 0 can
  // only restate it (the reader refuses one that differs): drop it, so the identified payload takes
  // effect from t = 0; later steps are the scenario's pick-ups and stay.
  Problem base = problem;
  if (payload && !base.payload_schedule.empty() && base.payload_schedule.front().t == 0.0)
    base.payload_schedule.erase(base.payload_schedule.begin());
  return with_problem_values(base, set);
}

nlohmann::json greybox_summary(const Problem& problem, const GreyBoxJob& job, const GreyBoxReport& r,
                               const std::string& log_path) {
  nlohmann::json j;
  put_status(j, status_of(r.status, r.message));
  if (!r.message.empty()) j["status_message"] = r.message;  // the earlier name
  j["reasons"] = reasons_json(r.reasons);
  const auto& a = job.acceptance;
  j["acceptance"] = {{"bound_rel", a.bound_rel},           {"split_sigmas", a.split_sigmas},
                     {"split_resolution_rel", a.split_resolution_rel},
                     {"start_sigmas", a.start_sigmas},     {"start_cost_rel", a.start_cost_rel},
                     {"min_fit_percent", a.min_fit_percent}};
  j["log"] = log_path;
  j["problem"] = problem.source;
  j["model"] = "grey-box TLFM: the problem's assumed-mode arm with the estimated parameters free";
  j["inputs"] = {"tau1", "tau2"};
  j["outputs"] = job.outputs;
  j["protocol"] = r.protocol;
  nlohmann::json params;
  for (size_t i = 0; i < job.keys.size(); ++i) {
    const auto k = static_cast<Eigen::Index>(i);
    params[job.keys[i]] = {{"value", r.fit.values(k)}, {"sigma", json_number(r.fit.sigma(k))}, {"start", r.starts.front().start(k)}};
  }
  j["parameters"] = params;
  if (r.fit.correlation.size()) j["correlation"] = json_rows(r.fit.correlation);
  j["identifiability"] = {{"column_scaled_condition", r.fit.scaled_condition},
                          {"weakest_directions", r.fit.weak_directions}};
  if (!r.fit.covariance_note.empty()) j["covariance_note"] = r.fit.covariance_note;
  j["sigma_residual"] = r.fit.residual_sigma;
  j["uncertainty"] =
      "sigma = formal 1-sigma of the output error of the joined trajectory (the segments' continuity as constraints: "
      "the free quantities are the parameters and the first state), scaled by the residual variance of the outputs "
      "divided by their standard deviations: valid only for independent N(0, sigma^2) scaled output errors; compare "
      "the split-record and start spreads";
  nlohmann::json halves = nlohmann::json::array();
  for (const auto& h : r.halves) {
    nlohmann::json hj;
    for (size_t i = 0; i < job.keys.size(); ++i)
      hj[job.keys[i]] = {{"value", h.values(static_cast<Eigen::Index>(i))}, {"sigma", json_number(h.sigma(static_cast<Eigen::Index>(i)))}};
    halves.push_back({{"parameters", hj}, {"converged", h.converged}});
  }
  nlohmann::json split = {{"halves", halves}, {"protocol", "each half of the estimation part fitted alone from the full fit"}};
  if (r.halves.size() == 2) {
    nlohmann::json spread;
    for (size_t i = 0; i < job.keys.size(); ++i) {
      const auto k = static_cast<Eigen::Index>(i);
      const double d = std::abs(r.halves[0].values(k) - r.halves[1].values(k));
      spread[job.keys[i]] = {{"difference", d}, {"over_sigma", json_number(d / r.fit.sigma(k))}};
    }
    split["spread"] = spread;
  }
  j["split_record"] = split;
  nlohmann::json fit, vaf;
  for (size_t o = 0; o < job.outputs.size(); ++o) {
    const auto k = static_cast<Eigen::Index>(o);
    fit[job.outputs[o]] = json_number(r.fit_validation.size() ? r.fit_validation(k) : NAN);
    vaf[job.outputs[o]] = json_number(r.vaf_validation.size() ? r.vaf_validation(k) : NAN);
  }
  j["fit_percent"] = fit;
  j["vaf_percent"] = vaf;
  j["frequencies_hz"] = {{"clamped_mass_link1", r.clamped_hz[0]},
                         {"clamped_mass_link2", r.clamped_hz[1]},
                         {"joints_locked", std::vector<double>(r.locked_hz.data(), r.locked_hz.data() + r.locked_hz.size())}};
  j["damping"] = r.identified.damping.modal_zeta;
  nlohmann::json starts = nlohmann::json::array();
  for (const auto& s : r.starts)
    starts.push_back({{"start", std::vector<double>(s.start.data(), s.start.data() + s.start.size())},
                      {"values", std::vector<double>(s.values.data(), s.values.data() + s.values.size())},
                      {"cost", s.cost},
                      {"converged", s.converged},
                      {"iterations", s.iterations}});
  j["starts"] = starts;
  {
    nlohmann::json spread;
    for (size_t i = 0; i < job.keys.size() && r.start_spread.size() == static_cast<Eigen::Index>(job.keys.size()); ++i) {
      const auto k = static_cast<Eigen::Index>(i);
      spread[job.keys[i]] = {{"spread", json_number(r.start_spread(k))}, {"over_sigma", json_number(r.start_spread(k) / r.fit.sigma(k))}};
    }
    j["starts_agreement"] = {{"best_starts", r.best_starts},
                             {"protocol", fmt::format("the converged starts within {} % of the best cost; spread = max - min "
                                                      "of each parameter over them (fitted at the problem's mode basis)",
                                                      100 * job.acceptance.start_cost_rel)},
                             {"spread", spread}};
  }
  j["ceres"] = r.fit.message;
  j["iterations"] = r.fit.iterations;
  j["substeps"] = r.fit.substeps;
  j["max_continuity_gap"] = r.fit.max_continuity_gap;
  j["notes"] = r.notes;
  j["time_s"] = r.time_s;
  j["problem_file"] = greybox_problem_file(r);
  return j;
}

std::string held_torque_note(const Problem& p, const Mat& u, double dt) {
  const double T = p.simulation.control_period;
  if (!(dt > T * (1 + 1e-6)) || u.rows() < 3) return {};
  long changed = 0;
  for (Eigen::Index k = 1; k < u.rows(); ++k) changed += (u.row(k) - u.row(k - 1)).cwiseAbs().maxCoeff() > 0;
  const double share = static_cast<double>(changed) / static_cast<double>(u.rows() - 1);
  if (share < 0.5) return {};
  return fmt::format("held torque: the log's rows are {} s apart, the problem's control period is {} s, and the torque "
                     "changes between {:.0f} % of the rows — if a controller changed it every hold, it was not held "
                     "between the rows as the fit assumes (its estimates are then biased): log at the control period "
                     "(simulation.output_period: {})",
                     dt, T, 100 * share, T);
}

std::string greybox_problem_file(const GreyBoxReport& r) {
  return r.ok() ? "identified.problem.yaml" : "candidate.problem.yaml";
}

std::string write_greybox_files(const StagedDirectory& dir, const Problem& problem, const GreyBoxJob& job,
                                const GreyBoxReport& r,
                                const std::string& log_path, bool plots) {
  const fs::path d = dir.path();
  write_file_atomic(d / "summary.json", greybox_summary(problem, job, r, log_path).dump(2) + "\n");
  write_file_atomic(d / "versions.json", versions_json());
  // Only an accepted fit is written as identified; any other is a candidate, for inspection.
  std::string head = r.ok() ? fmt::format("# {} with the parameters identified by flexarm identify from {}:\n",
                                          printable(problem.source), printable(log_path))
                            : fmt::format("# NOT IDENTIFIED — status {}: {}\n# The estimates of a fit that failed its "
                                          "checks, for inspection only: {} with them, from {}:\n",
                                          to_string(r.status), printable(r.message), printable(problem.source),
                                          printable(log_path));
  for (size_t i = 0; i < job.keys.size(); ++i)
    head += fmt::format("#   {} = {:.10g} +- {:.3g} (1 sigma, formal)\n", job.keys[i], r.fit.values(static_cast<Eigen::Index>(i)),
                        r.fit.sigma(static_cast<Eigen::Index>(i)));
  write_file_atomic(d / greybox_problem_file(r), head + to_yaml(identified_problem(problem, job, r)));
  write_file_atomic(d / "job.yaml",
                    fmt::format("# Resolved options of this run\nlog: {}\nproblem: {}\nestimate: {}\ninputs: [tau1, tau2]\n"
                                "outputs: {}\nsample_time: {}\nsplit: {}\nsegment_samples: {}\nstarts: {}\nseed: {}\n",
                                yaml_string(log_path), yaml_string(problem.source), yaml_list(job.keys),
                                yaml_list(job.outputs),
                                job.dt, job.split, job.segment_samples, job.starts, job.seed));
  if (r.yhat_validation.size() == 0) return "no validation run: no figure";
  Vec time(r.y_validation.rows());
  for (Eigen::Index t = 0; t < time.size(); ++t) time(t) = static_cast<double>(r.n_estimation + t) * job.dt;
  return write_validation(d, job.outputs, time, true, r.y_validation, r.yhat_validation, r.fit_validation,
                          r.vaf_validation, "grey-box, free run from a fitted initial state", plots);
}

std::string greybox_table(const Problem& problem, const GreyBoxJob& job, const GreyBoxReport& r) {
  std::string s = fmt::format("grey-box fit of {} parameter(s) of {}: {}\n{}  {}\n\n", job.keys.size(), problem.source,
                              status_line(r.status, r.message), more_reasons(r.reasons), r.protocol);
  s += fmt::format("  {:<34} {:>14} {:>11} {:>14}   split halves\n", "parameter", "value", "sigma", "start");
  for (size_t i = 0; i < job.keys.size(); ++i) {
    const auto k = static_cast<Eigen::Index>(i);
    s += fmt::format("  {:<34} {:>14.7g} {:>11.3g} {:>14.7g}", job.keys[i], r.fit.values(k), r.fit.sigma(k),
                     r.starts.front().start(k));
    for (const auto& h : r.halves) s += fmt::format("   {:.6g}", h.values(k));
    s += "\n";
  }
  for (const auto& w : r.fit.weak_directions) s += "  weakest: " + w + "\n";
  if (r.starts.size() > 1 && r.start_spread.size() == static_cast<Eigen::Index>(job.keys.size())) {
    s += fmt::format("  starts: {} of {} within {} % of the best cost; their spread / sigma:", r.best_starts.size(),
                     r.starts.size(), 100 * job.acceptance.start_cost_rel);
    for (size_t i = 0; i < job.keys.size(); ++i)
      s += fmt::format(" {:.3g}", r.start_spread(static_cast<Eigen::Index>(i)) / r.fit.sigma(static_cast<Eigen::Index>(i)));
    s += "\n";
  }
  s += "  clamped-mass frequencies [Hz]:";
  for (int i = 0; i < 2; ++i)
    for (const double f : r.clamped_hz[static_cast<size_t>(i)]) s += fmt::format(" {:.5g} (link {})", f, i + 1);
  s += "\n  joints locked [Hz]:";
  for (Eigen::Index i = 0; i < r.locked_hz.size(); ++i) s += fmt::format(" {:.5g}", r.locked_hz(i));
  s += "\n\n  output         FIT %      VAF %   (validation, free run)\n";
  for (size_t o = 0; o < job.outputs.size() && r.fit_validation.size(); ++o)
    s += fmt::format("  {:<10} {:>9.3f} {:>10.4f}\n", job.outputs[o], r.fit_validation(static_cast<Eigen::Index>(o)),
                     r.vaf_validation(static_cast<Eigen::Index>(o)));
  s += fmt::format("  residual sigma {:.4g} (outputs scaled by their std), largest continuity gap {:.3g}; {} Ceres "
                   "iterations, {:.2f} s\n",
                   r.fit.residual_sigma, r.fit.max_continuity_gap, r.fit.iterations, r.time_s);
  for (const auto& n : r.notes) s += "  note: " + n + "\n";
  return s;
}

}  // namespace flexarm
