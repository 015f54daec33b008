// flexarm riccati INPUT | --plant PROBLEM [--linearize-at q] [--method M|all] [--discount V] [--json]
#include <algorithm>
#include <cmath>
#include <complex>
#include <iostream>
#include <optional>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <nlohmann/json.hpp>

#include "cli/commands.hpp"
#include "cli/problem_options.hpp"
#include "flexarm/io/atomic_output.hpp"
#include "flexarm/io/json.hpp"
#include "flexarm/io/versions.hpp"
#include "flexarm/core/error.hpp"
#include "flexarm/schema/problem.hpp"
#include "flexarm/schema/problem_setup.hpp"
#include "flexarm/riccati_job/riccati_input.hpp"
#include "flexarm/model/arm_dynamics.hpp"
#include "flexarm/riccati/riccati.hpp"

namespace flexarm::cli {
namespace {

struct RiccatiArgs {
  std::string input, plant, method{"auto"};
  std::vector<double> at;
  std::vector<std::string> sets;
  std::optional<double> discount;  ///< unset: the input's own
  std::string out;
  bool json{false}, force{false};
};


nlohmann::json to_json(const RiccatiResult& r) {
  nlohmann::json j;
  put_status(j, status_of(r.status, r.ok() ? std::string() : r.message));
  j["method"] = method_label(r);
  j["X"] = json_rows(r.X);
  j["K"] = json_rows(r.K);
  nlohmann::json ev = nlohmann::json::array();
  for (const auto& l : r.closed_loop_eigenvalues) ev.push_back({l.real(), l.imag()});
  j["closed_loop_eigenvalues"] = ev;
  j["residual_rel"] = r.residual_rel;
  j["symmetry_error"] = r.symmetry_error;
  j["stabilizing"] = r.stabilizing;
  j["near_boundary"] = r.near_boundary;
  j["boundary_distance"] = r.boundary_distance;
  j["condition_U11"] = r.condition;
  if (std::isfinite(r.forward_error)) j["forward_error_estimate"] = r.forward_error;
  j["iterations"] = r.iterations;
  j["time_s"] = r.time_s;
  j["diagnostics"] = r.diagnostics;
  return j;
}

RiccatiInput plant_input(const RiccatiArgs& a) {
  const Problem p = load_problem_with(a.plant, a.sets);
  const ArmModel model(p.plant);
  const int n = model.nq();
  const Vec q = configuration_arg(a.at, n);
  // Equilibrium torque: with zero velocity the model has h = 0 and K q acts on deflections only, so an
  // equilibrium needs zero deflections; the joints can be anywhere.
  if (q.tail(n - 2).norm() > 0)
    throw InputError("--q: deflections must be zero (the arm is only in equilibrium undeflected)");
  const auto lin = linearize(model, model.nominal_inertia(), q, Vec::Zero(n), Vec2::Zero());
  RiccatiInput in;
  in.name = p.name + " linearised";
  in.problem.A = lin.A;
  in.problem.B = lin.Bu;
  if (p.lqr_Q.size()) {
    in.problem.Q = p.lqr_Q;
    in.problem.R = p.lqr_R;
    in.note = fmt::format("Q, R from the key 'lqr' of {}", a.plant);
  } else if (p.controllers.defines("lqr")) {
    const LqrWeights w = lqr_weights(p, model);
    in.problem.Q = w.Q;
    in.problem.R = w.R;
    in.note = fmt::format("Q, R from controllers.lqr of {} (weights: {}); this is the continuous-time CARE: the lqr "
                          "controller solves the DARE of the same weights at the {} s hold with the cost integrated "
                          "over it (its run writes lqr_design.json)",
                          a.plant, p.controllers.lqr.weights, p.simulation.control_period);
  } else {
    // The RL controller's weights on [e1, e2, de1, de2] act on the joint angles and rates; deflections
    // unweighted (the modes are observable through the joints: the LQR still stabilises them).
    const RlSpec& rl = p.controllers.rl;
    in.problem.Q = Mat::Zero(2 * n, 2 * n);
    for (int j = 0; j < 2; ++j) {
      in.problem.Q(j, j) = rl.Q[static_cast<size_t>(j)];
      in.problem.Q(n + j, n + j) = rl.Q[static_cast<size_t>(2 + j)];
    }
    in.problem.R = Eigen::Vector2d(rl.R[0], rl.R[1]).asDiagonal();
    in.note = fmt::format("no key 'lqr' in {}: Q, R are controllers.rl's {} weights on the joint angles and rates, "
                          "deflections unweighted",
                          a.plant, p.controllers.defines("rl") ? "" : "(default) ");
  }
  return in;
}

/// A matrix a row per line, "[a, b, ...]" with `digits` significant digits.
void print_matrix_rows(const Mat& M, int digits) {
  for (Eigen::Index i = 0; i < M.rows(); ++i) {
    std::string row;
    for (Eigen::Index k = 0; k < M.cols(); ++k) row += fmt::format("{}{:.{}g}", k ? ", " : "", M(i, k), digits);
    fmt::print("  [{}]\n", row);
  }
}

void run_riccati(const RiccatiArgs& a, int& exit_code) {
  if (!a.out.empty()) check_output_folder(a.out, a.force ? ExistingOutput::kReplace : ExistingOutput::kRefuse);
  if (a.input.empty() == a.plant.empty()) throw InputError("give either an INPUT file or --plant PROBLEM");
  if (a.plant.empty() && (!a.sets.empty() || !a.at.empty())) throw InputError("--set and --q need --plant PROBLEM");
  RiccatiInput in = a.plant.empty() ? load_riccati_input(a.input) : plant_input(a);
  if (a.discount && (!std::isfinite(*a.discount) || *a.discount < 0))
    throw InputError(fmt::format("--discount {}: must be a finite number >= 0 (a rate for a continuous problem, a "
                                 "factor in (0, 1] for a discrete one)",
                                 *a.discount));
  if (a.discount) {
    if (in.problem.domain == TimeDomain::kContinuous) {
      in.problem.discount_rate = *a.discount;
    } else {
      if (!(*a.discount > 0 && *a.discount <= 1))
        throw InputError(fmt::format("--discount for a discrete problem is the factor gamma in (0, 1], got {}", *a.discount));
      in.problem.discount = *a.discount;
    }
  }
  std::vector<std::string> methods;
  if (a.method == "all") {
    methods = {"auto", "schur", "qz", "newton", "ipopt-p", "ipopt-gain"};
  } else {
    if (!parse_riccati_method(a.method))
      throw InputError(
          fmt::format("--method must be auto, schur, qz, newton, ipopt-p, ipopt-gain or all, got '{}'", a.method));
    methods = {a.method};
  }
  std::vector<RiccatiResult> results;
  for (const auto& m : methods) {
    RiccatiOptions o;
    o.method = *parse_riccati_method(m);
    o.K0 = in.K0;
    results.push_back(solve_riccati(in.problem, o));
  }
  const auto& first = results.front();
  // The certified closed loop of the first method (RiccatiResult::closed_loop_eigenvalues), least stable first.
  std::vector<std::complex<double>> closed = first.closed_loop_eigenvalues;
  std::sort(closed.begin(), closed.end(), [](std::complex<double> x, std::complex<double> y) {
    return x.real() != y.real() ? x.real() > y.real() : x.imag() < y.imag();
  });
  const bool continuous = in.problem.domain == TimeDomain::kContinuous;
  {
    nlohmann::json j = to_json(first);
    j["input"] = in.name;
    if (!in.note.empty()) j["weights"] = in.note;
    j["time_domain"] = in.problem.domain == TimeDomain::kContinuous ? "continuous" : "discrete";
    if (in.X_known && first.X.rows() == in.X_known->rows() && first.X.cols() == in.X_known->cols())
      j["relerr_X_known"] = (first.X - *in.X_known).norm() / in.X_known->norm();
    j["methods"] = nlohmann::json::object();
    for (size_t i = 0; i < results.size(); ++i) {
      nlohmann::json m = to_json(results[i]);
      if (results[i].X.size() && first.X.size() && results[i].X.rows() == first.X.rows())
        m["agreement_rel"] = (results[i].X - first.X).norm() / std::max(first.X.norm(), 1e-300);
      j["methods"][methods[i]] = m;
    }
    j["gain_convention"] = "u = -K x";
    if (!a.out.empty()) {
      StagedDirectory dir(a.out, a.force ? ExistingOutput::kReplace : ExistingOutput::kRefuse);
      write_file_atomic(dir.path() / "summary.json", j.dump(2) + "\n");
      write_file_atomic(dir.path() / "versions.json", versions_json());
      dir.commit();
      j["results"] = a.out;
    }
    if (a.json) std::cout << j.dump(2) << "\n";
  }
  if (!a.json) {
    fmt::print("{} ({}, n = {}, m = {})\n", in.name,
               in.problem.domain == TimeDomain::kContinuous ? "continuous" : "discrete", in.problem.A.rows(),
               in.problem.B.cols());
    if (!in.note.empty()) fmt::print("  {}\n", in.note);
    for (const auto& d : first.diagnostics) fmt::print("  {}\n", d);
    fmt::print("\n{:<10} {:<26} {:<16} {:>11} {:>11} {:>11} {:>9}\n", "method", "status", "solved by", "residual",
               "agreement", "cond U11", "time ms");
    for (size_t i = 0; i < results.size(); ++i) {
      const auto& r = results[i];
      const double agree = r.X.size() && first.X.size() && r.X.rows() == first.X.rows()
                               ? (r.X - first.X).norm() / std::max(first.X.norm(), 1e-300)
                               : NAN;
      fmt::print("{:<10} {:<26} {:<16} {:>11.3e} {:>11.3e} {:>11.3e} {:>9.3f}\n", methods[i], to_string(r.status),
                 method_label(r), r.residual_rel, agree, r.condition, 1e3 * r.time_s);
      if (!r.ok() && !r.message.empty()) fmt::print("           {}\n", r.message);
    }
    if (first.X.size()) {
      fmt::print("\nK (u = -K x) of {}:\n", methods.front());
      print_matrix_rows(first.K, 10);
      if (first.X.rows() <= 12) {
        fmt::print("\nX of {}:\n", methods.front());
        print_matrix_rows(first.X, 8);
      } else {
        fmt::print("\nX: {} x {} (in --json and --out's summary.json)\n", first.X.rows(), first.X.cols());
      }
      fmt::print("\nclosed-loop eigenvalues of A - B K ({}):\n", continuous ? "stable: Re < 0" : "stable: |z| < 1");
      if (in.problem.discount_rate > 0 || in.problem.discount < 1)
        fmt::print("  (of the discounted problem the solver certifies)\n");
      for (const std::complex<double>& z : closed)
        fmt::print("  {:+.8g}{:+.8g}i{}\n", z.real(), z.imag(),
                   continuous ? "" : fmt::format("  |z| = {:.9g}", std::abs(z)));
    }
    if (!a.out.empty()) fmt::print("results: {}\n", a.out);
  }
  exit_code = first.ok() ? kExitOk : kExitNotOk;
}

}  // namespace

void add_riccati_command(CLI::App& app, int& exit_code) {
  auto a = std::make_shared<RiccatiArgs>();
  CLI::App* sub = app.add_subcommand("riccati", "Solve a CARE/DARE (LQR): direct Schur/QZ, Newton, or Ipopt");
  sub->add_option("input", a->input, "JSON/YAML with A, B, Q, R (S, kind/collection/time_domain, discount optional)");
  sub->add_option("--plant", a->plant, "Problem YAML: the CARE of the arm's continuous linearisation, with Q, R from its lqr key, else "
                  "controllers.lqr's weights, else controllers.rl's");
  sub->add_option("--q,--linearize-at", a->at,
                  "Configuration q for --plant (nq values; zero deflections; --linearize-at is the old spelling)")
      ->delimiter(',');
  add_set_option(sub, a->sets, "the --plant problem");
  sub->add_option("--method", a->method, "auto | schur | qz | newton | ipopt-p | ipopt-gain | all");
  sub->add_option("--discount", a->discount, "continuous: rate alpha [1/s]; discrete: factor gamma");
  add_output_options(sub, {.out = &a->out, .force = &a->force, .json = &a->json, .no_plots = nullptr,
                          .default_out = "none: without --out nothing is written"});
  sub->callback([a, &exit_code] { run_riccati(*a, exit_code); });
}

}  // namespace flexarm::cli
