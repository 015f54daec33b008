#include "flexarm/learning_job/learn_output.hpp"

#include "flexarm/io/gnuplot.hpp"
#include "flexarm/io/script_string.hpp"

#include <cstdlib>
#include <filesystem>
#include <map>

#include <cmath>

#include <fmt/format.h>

#include "flexarm/io/json.hpp"
#include "flexarm/learning_job/learn_problem.hpp"
#include "flexarm/schema/run_output.hpp"
#include "flexarm/io/versions.hpp"

namespace flexarm {
namespace {

namespace fs = std::filesystem;

nlohmann::json number_or_null(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
}
nlohmann::json count_or_null(const std::optional<long>& v) { return v ? nlohmann::json(*v) : nlohmann::json(nullptr); }

}  // namespace

nlohmann::json learn_summary(const LearnProblem& problem, const LearnJob& job, double wall_time_s) {
  nlohmann::json j;
  put_status(j, job.status());
  j["problem"] = problem.name;
  j["time_domain"] = problem.plant.domain == TimeDomain::kContinuous ? "continuous" : "discrete";
  j["notes"] = job.notes;
  j["wall_time_s"] = wall_time_s;
  j["algorithms"] = nlohmann::json::object();
  for (const auto& r : job.reports) {
    nlohmann::json a;
    put_status(a, r.status());
    a["learner_status"] = r.trace.status_text();
    a["verdict"] = r.verdict;
    a["checked_against"] = r.problem_label;
    if (r.x_scale.size()) {
      const auto vec = [](const Vec& v) { return std::vector<double>(v.data(), v.data() + v.size()); };
      a["coordinates"] = {{"x_scale", vec(r.x_scale)},
                          {"u_scale", vec(r.u_scale)},
                          {"chosen_from", "Bryson's scales of the cost: u_scale = diag(R)^-1/2, x_scale = diag(Q)^-1/2 "
                                          "(a state Q does not weigh: its RMS under K0 and probing of the inputs' scale)"}};
    } else {
      a["coordinates"] = "the problem's";
    }
    a["reference_status"] = r.reference.ok() ? std::string("ok") : std::string(to_string(r.reference.status));
    a["reference_residual_rel"] = r.reference.residual_rel;
    const bool any = !r.trace.iterates.empty();
    a["P"] = any ? json_rows(r.trace.iterates.back().P) : nlohmann::json(nullptr);
    a["K"] = any ? json_rows(r.trace.iterates.back().K) : nlohmann::json(nullptr);
    a["P_star"] = json_rows(r.reference.X);
    a["K_star"] = json_rows(r.reference.K);
    a["K0"] = json_rows(r.K0);
    a["rel_err_P"] = number_or_null(r.rel_err_P);
    a["rel_err_K"] = number_or_null(r.rel_err_K);
    a["samples"] = r.trace.samples;
    a["seconds"] = r.trace.seconds;
    a["samples_to_1e-3"] = count_or_null(r.samples_to_1e3);
    a["samples_to_1e-8"] = count_or_null(r.samples_to_1e8);
    a["seconds_to_1e-3"] = number_or_null(r.seconds_to_1e3);
    a["seconds_to_1e-8"] = number_or_null(r.seconds_to_1e8);
    nlohmann::json its = nlohmann::json::array();
    for (size_t l = 0; l < r.trace.iterates.size(); ++l) {
      const auto& it = r.trace.iterates[l];
      const auto& c = r.checks[l];
      // rel_err_*: null when the reference failed (see "reference").
      nlohmann::json x = {{"iteration", it.iteration},           {"samples", it.samples},
                          {"seconds", it.seconds},               {"rank", it.rank},
                          {"unknowns", it.unknowns},             {"condition", it.condition},
                          {"rel_err_P", number_or_null(c.rel_err_P)}, {"rel_err_K", number_or_null(c.rel_err_K)},
                          {"rel_dev_P_newton", number_or_null(c.rel_dev_P)},
                          {"rel_dev_K_newton", number_or_null(c.rel_dev_K)}};
      if (r.identified) {
        x["rel_dev_P_newton_identified"] = number_or_null(c.rel_dev_P_identified);
        x["rel_dev_K_newton_identified"] = number_or_null(c.rel_dev_K_identified);
      }
      x["stabilizing"] = c.stabilizing;
      x["P"] = json_rows(it.P);
      x["K"] = json_rows(it.K);
      its.push_back(x);
    }
    a["iterations"] = its;
    if (r.identified) {
      nlohmann::json id;
      id["A"] = json_rows(r.A_id);
      id["B"] = json_rows(r.B_id);
      id["one_step_residual_rel"] = number_or_null(r.id_residual_rel);
      put_status(id, status_of(r.identified_reference.status, r.identified_reference.message));
      id["P_star"] = json_rows(r.identified_reference.X);
      id["K_star"] = json_rows(r.identified_reference.K);
      id["rel_err_P"] = number_or_null(r.rel_err_P_identified);
      id["rel_err_K"] = number_or_null(r.rel_err_K_identified);
      a["identified_model"] = id;
      a["nominal_model"] = {{"A", json_rows(r.problem.A)}, {"B", json_rows(r.problem.B)}};
    }
    j["algorithms"][to_string(r.algorithm)] = a;
  }
  return j;
}

std::string learn_trace_csv(const LearnJob& job) {
  // K's entries as K<row>_<col> (1-based), as rl_updates.csv and rl_modal_updates.csv name them.
  Eigen::Index krows = 0, kcols = 0;
  for (const auto& r : job.reports)
    if (!r.trace.iterates.empty() && r.trace.iterates[0].K.size() > krows * kcols) {
      krows = r.trace.iterates[0].K.rows();
      kcols = r.trace.iterates[0].K.cols();
    }
  std::string out =
      "algorithm,iteration,samples,seconds,rank,unknowns,condition,rel_err_P,rel_err_K,rel_dev_P_newton,"
      "rel_dev_K_newton,stabilizing,rel_dev_P_newton_identified,rel_dev_K_newton_identified";
  for (Eigen::Index i = 0; i < krows; ++i)
    for (Eigen::Index k = 0; k < kcols; ++k) out += fmt::format(",K{}_{}", i + 1, k + 1);
  out += "\n";
  for (const auto& r : job.reports) {
    for (size_t l = 0; l < r.trace.iterates.size(); ++l) {
      const auto& it = r.trace.iterates[l];
      const auto& c = r.checks[l];
      out += fmt::format("{},{},{},{:.6g},{},{},{:.6g},{:.6e},{:.6e},{:.6e},{:.6e},{}", to_string(r.algorithm),
                         it.iteration, it.samples, it.seconds, it.rank, it.unknowns, it.condition, c.rel_err_P,
                         c.rel_err_K, c.rel_dev_P, c.rel_dev_K, c.stabilizing ? 1 : 0);
      out += fmt::format(",{:.6e},{:.6e}", c.rel_dev_P_identified, c.rel_dev_K_identified);
      for (Eigen::Index i = 0; i < it.K.rows(); ++i)
        for (Eigen::Index k = 0; k < it.K.cols(); ++k) out += fmt::format(",{:.17g}", it.K(i, k));
      out += "\n";
    }
  }
  return out;
}

namespace {

std::string convergence_plot(const StagedDirectory& dir, const LearnJob& job) {
  const fs::path d = dir.path();
  fs::create_directories(d / "plots");
  std::string s = fmt::format(
      "set terminal pngcairo noenhanced size 1200,500 font 'Sans,9'\nset output 'convergence.png'\n"
      "set datafile separator ','\n"
      "set logscale y\nset format y '%.0e'\nset grid\nset key top right\nset ylabel 'relative error'\n"
      "set multiplot layout 1,2 title 'Policy iterates against the Riccati solution (solid: P, dashed: K)'\n");
  std::string by_it = "plot ", by_samples = "plot ";
  int color = 1;
  const std::string csv = script_string("../trace.csv");
  for (const auto& r : job.reports) {
    if (r.trace.iterates.empty()) continue;
    const std::string name = to_string(r.algorithm);
    const std::string sel = fmt::format("(strcol(1) eq {} ? ", script_string(name));
    for (int which = 0; which < 2; ++which) {
      std::string& p = which == 0 ? by_it : by_samples;
      const char* x = which == 0 ? "$2" : "$3";
      p += fmt::format(
          "{}{} every ::1 using {}{}:0/0):{}{}:0/0) with linespoints lc {} lw 1.5 pt 7 ps 0.6 title {}, "
          "{} every ::1 using {}{}:0/0):{}{}:0/0) with linespoints lc {} lw 1.5 dt 2 pt 6 ps 0.6 title {}",
          p == "plot " ? "" : ", ", csv, sel, x, sel, "$8", color, script_string(name + " P"), csv, sel, x, sel, "$9",
          color, script_string(name + " K"));
    }
    ++color;
  }
  if (color == 1) return "no iterates to plot";
  s += "set title 'against policy iteration'\nset xlabel 'iteration l'\n" + by_it + "\n";
  s += "set title 'against samples used'\nset xlabel 'samples (transitions or intervals)'\nset logscale x\n" +
       by_samples + "\nunset multiplot\n";
  return run_gnuplot(d / "plots", "convergence", s);
}

}  // namespace

std::string write_learn_files(const StagedDirectory& dir, const LearnProblem& problem, const LearnJob& job,
                              double wall_time_s, bool plots) {
  const fs::path d = dir.path();
  write_file_atomic(d / "trace.csv", learn_trace_csv(job));
  write_file_atomic(d / "summary.json", learn_summary(problem, job, wall_time_s).dump(2) + "\n");
  write_file_atomic(d / "problem.resolved.yaml", to_yaml(problem));
  write_file_atomic(d / "versions.json", versions_json());
  return plots ? convergence_plot(dir, job) : std::string();
}

std::string learn_table(const LearnJob& job) {
  std::string out = fmt::format("{:<13} {:>5} {:>8} {:>11} {:>11} {:>10} {:>10} {:>9}  {}\n", "algorithm", "iters",
                                "samples", "|P-P*|/|P*|", "|K-K*|/|K*|", "n to 1e-3", "n to 1e-8", "time ms",
                                "learner status");
  for (const auto& r : job.reports) {
    auto n = [](const std::optional<long>& v) { return v ? std::to_string(*v) : std::string("-"); };
    auto e = [](double v) { return std::isfinite(v) ? fmt::format("{:.3e}", v) : std::string("unknown"); };  // no reference
    out += fmt::format("{:<13} {:>5} {:>8} {:>11} {:>11} {:>10} {:>10} {:>9.2f}  {}\n", to_string(r.algorithm),
                       r.trace.iterates.size(), r.trace.samples, e(r.rel_err_P), e(r.rel_err_K), n(r.samples_to_1e3),
                       n(r.samples_to_1e8), 1e3 * r.trace.seconds, r.trace.status_text());
  }
  out += "\n";
  for (const auto& r : job.reports) {
    out += fmt::format("{}: checked against the {}\n  {}\n", to_string(r.algorithm), r.problem_label, r.verdict);
    if (r.x_scale.size())
      out += fmt::format("  learned in scaled coordinates (x_scale {:.3g} .. {:.3g}, u_scale {:.3g} .. {:.3g}: Bryson's scales "
                         "of Q and R); batch {} samples, regression condition {:.3g}\n",
                         r.x_scale.minCoeff(), r.x_scale.maxCoeff(), r.u_scale.minCoeff(), r.u_scale.maxCoeff(),
                         r.trace.samples, r.trace.iterates.empty() ? NAN : r.trace.iterates.back().condition);
    if (r.identified && !r.trace.iterates.empty()) {
      auto gains = [](const Mat& K) {
        // The 4-state joint error [e1, e2, de1, de2]: the PD gains; otherwise (the modal state) the joint
        // blocks of K (theta_i and dtheta_i columns, x = [q; qdot]) and its norm.
        if (K.rows() == 2 && K.cols() == 4)
          return fmt::format("Kp = ({:.4g}, {:.4g}), Kd = ({:.4g}, {:.4g})", K(0, 0), K(1, 1), K(0, 2), K(1, 3));
        const auto n = K.cols() / 2;
        return fmt::format("K[theta] = ({:.4g}, {:.4g}), K[dtheta] = ({:.4g}, {:.4g}), ||K|| = {:.4g} ({}x{})", K(0, 0),
                           K(1, 1), K(0, n), K(1, n + 1), K.norm(), K.rows(), K.cols());
      };
      out += fmt::format("  learned K:            {}\n", gains(r.trace.iterates.back().K));
      if (r.identified_reference.ok())
        out += fmt::format("  identified model K*:  {}\n", gains(r.identified_reference.K));
      if (r.reference.ok()) out += fmt::format("  nominal model K*:     {}\n", gains(r.reference.K));
    }
  }
  return out;
}

}  // namespace flexarm
