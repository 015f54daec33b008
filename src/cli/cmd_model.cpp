// flexarm model PROBLEM [--q ...] [--qdot ...] [--json]: modal data, K, B(q), h(q, qd).
#include <iostream>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <nlohmann/json.hpp>

#include "cli/commands.hpp"
#include "cli/problem_options.hpp"
#include "flexarm/io/json.hpp"
#include "flexarm/core/error.hpp"
#include "flexarm/schema/problem.hpp"
#include "flexarm/model/arm_dynamics.hpp"

namespace flexarm::cli {
namespace {

struct ModelArgs {
  std::string problem;
  std::vector<double> q, qdot;
  std::vector<std::string> sets;
  bool json{false};
};

std::vector<double> vec(const Vec& v) { return {v.data(), v.data() + v.size()}; }

void print_matrix(const char* title, const Mat& m) {
  fmt::print("{}:\n", title);
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    for (Eigen::Index k = 0; k < m.cols(); ++k) fmt::print(" {:>13.6e}", m(i, k));
    fmt::print("\n");
  }
}

void run_model(const ModelArgs& a) {
  const Problem p = load_problem_with(a.problem, a.sets);
  const ArmModel model(p.plant);
  const int n = model.nq();
  const Vec q = configuration_arg(a.q, n), qd = configuration_arg(a.qdot, n, "--qdot");
  const auto& terms = model.nominal_inertia();
  Mat B;
  mass_matrix(terms, q, B);
  ArmWorkspace ws(model);
  Vec h;
  bias_forces(terms, q, qd, ws, h);
  // h is quadratic in qdot: a velocity whose square overflows gives no number to print.
  if (!h.allFinite())
    throw InputError(fmt::format("--qdot [{}]: h(q, qdot) overflows (it is quadratic in qdot); give a velocity "
                                 "whose square is a double",
                                 fmt::join(std::vector<double>(qd.data(), qd.data() + qd.size()), ", ")));
  const Vec locked = locked_joint_frequencies_hz(model, terms, q);
  if (a.json) {
    nlohmann::json j;
    j["problem"] = p.name;
    j["nq"] = n;
    j["q"] = vec(q);
    j["qdot"] = vec(qd);
    for (int i = 0; i < 2; ++i) {
      const auto& m = model.modes(i);
      j["modes"].push_back({{"link", i + 1},
                            {"tip_mass", m.spec.tip_mass},
                            {"tip_inertia", m.spec.tip_inertia},
                            {"beta_l", m.beta_l},
                            {"frequencies_hz", m.freq_hz},
                            {"phi_tip", vec(m.phi_tip)},
                            {"dphi_tip", vec(m.dphi_tip)},
                            {"int_rho_phi", vec(m.int_rho_phi)},
                            {"int_rho_x_phi", vec(m.int_rho_x_phi)}});
    }
    j["K"] = json_rows(model.stiffness());
    j["D"] = json_rows(model.damping());
    j["M"] = json_rows(B);
    j["h"] = vec(h);
    j["locked_joint_frequencies_hz"] = vec(locked);
    std::cout << j.dump(2) << "\n";
    return;
  }
  fmt::print("problem {} ({}): nq = {}, inertia expansion {}\n", p.name, p.source, n,
             to_string(p.plant.inertia_expansion));
  for (int i = 0; i < 2; ++i) {
    const auto& m = model.modes(i);
    fmt::print("\nlink {}: clamped-mass modes with tip mass {:.6g} kg, tip inertia {:.6g} kg m^2\n", i + 1,
               m.spec.tip_mass, m.spec.tip_inertia);
    fmt::print("  {:>4} {:>10} {:>11} {:>10} {:>11} {:>11} {:>12}\n", "mode", "beta*l", "freq [Hz]", "phi(l)",
               "phi'(l)", "int rho phi", "int rho x phi");
    for (int k = 0; k < m.count(); ++k)
      fmt::print("  {:>4} {:>10.6f} {:>11.5f} {:>10.5f} {:>11.5f} {:>11.6f} {:>12.6f}\n", k + 1,
                 m.beta_l[static_cast<size_t>(k)], m.freq_hz[static_cast<size_t>(k)], m.phi_tip(k), m.dphi_tip(k),
                 m.int_rho_phi(k), m.int_rho_x_phi(k));
  }
  fmt::print("\nnatural frequencies of the assembled arm, joints locked at q [Hz]: {:.5f}\n",
             fmt::join(vec(locked), ", "));
  fmt::print("\nq    = [{:.6g}]\nqdot = [{:.6g}]\n\n", fmt::join(vec(q), ", "), fmt::join(vec(qd), ", "));
  print_matrix("K (stiffness)", model.stiffness());
  print_matrix("M = B(q) (inertia)", B);
  fmt::print("h(q, qdot) = [{:.6e}]\n", fmt::join(vec(h), ", "));
}

}  // namespace

void add_model_command(CLI::App& app, int& exit_code) {
  auto args = std::make_shared<ModelArgs>();
  CLI::App* sub = app.add_subcommand("model", "Print the modal data, K, B(q) and h(q, qdot) of a problem's arm");
  sub->add_option("problem", args->problem, "Problem YAML file")->required();
  sub->add_option("--q", args->q, "Configuration q (nq comma-separated values) [rad, m]")->delimiter(',');
  sub->add_option("--qdot", args->qdot, "Velocity qdot (nq comma-separated values)")->delimiter(',');
  add_set_option(sub, args->sets);
  add_output_options(sub, {.json = &args->json});
  sub->callback([args, &exit_code] {
    run_model(*args);
    exit_code = kExitOk;
  });
}

}  // namespace flexarm::cli
