#include "flexarm/learning/learn_job.hpp"

#include <cmath>

#include <Eigen/Eigenvalues>
#include <fmt/format.h>

#include "flexarm/core/error.hpp"
#include "flexarm/core/zoh.hpp"
#include "flexarm/learning/quadratic_critic.hpp"
#include "flexarm/riccati/matrix_equations.hpp"

namespace flexarm {

const char* to_string(LearnOutcome o) {
  switch (o) {
    case LearnOutcome::kOk: return "ok";
    case LearnOutcome::kReferenceFailed: return "reference_failed";
    case LearnOutcome::kNoIterate: return "no_iterate";
    case LearnOutcome::kNotReached: return "not_reached";
  }
  return "?";
}

Status LearnJob::status() const {
  if (reports.empty()) return {"no_learner", "no learner ran"};
  for (const auto& r : reports)
    if (!r.ok) return {r.status().code, fmt::format("{}: {}", to_string(r.algorithm), r.verdict)};
  return {};
}

LearnAlgorithm default_learn_algorithm(TimeDomain d) {
  return d == TimeDomain::kContinuous ? LearnAlgorithm::kOffPolicy : LearnAlgorithm::kQLearning;
}

int learn_unknowns(LearnAlgorithm a, int n, int m) {
  switch (a) {
    case LearnAlgorithm::kQLearning: return quadratic_basis_size(n + m);
    case LearnAlgorithm::kOffPolicy: return quadratic_basis_size(n) + m * n;
    default: return quadratic_basis_size(n);
  }
}

namespace {

bool is_continuous(const RiccatiProblem& p) { return p.domain == TimeDomain::kContinuous; }

/// Stability margin of the closed loop A - B K of a problem, after its discount transformation:
/// < 0 means stable (spectral abscissa in continuous time, spectral radius - 1 in discrete time).
double stability_margin(const RiccatiProblem& p, const Mat& K) {
  const RiccatiProblem q = normalized(p);
  const Eigen::VectorXcd ev = (q.A - q.B * K).eigenvalues();
  return is_continuous(q) ? ev.real().maxCoeff() : ev.cwiseAbs().maxCoeff() - 1.0;
}

/// The problem a learner of the given time domain learns on this plant.
RiccatiProblem learner_problem(const LearnProblem& lp, bool continuous_learner, std::string& label) {
  const RiccatiProblem& p = lp.plant;
  if (continuous_learner == is_continuous(p)) {
    label = is_continuous(p) ? (p.discount_rate > 0 ? fmt::format("CARE (discount rate {} /s)", p.discount_rate)
                                                    : std::string("CARE"))
                             : (p.discount < 1 ? fmt::format("DARE (discount {})", p.discount) : std::string("DARE"));
    return p;
  }
  if (continuous_learner)
    throw InputError(fmt::format("{}: the plant is discrete-time; irl and off-policy learn continuous-time problems",
                                 lp.name));
  RiccatiProblem d;
  d.domain = TimeDomain::kDiscrete;
  const double dt = lp.sample_time;
  Mat Ad, Bd;
  zoh_discretize(p.A, p.B, dt, Ad, Bd);
  d.A = Ad;
  d.B = Bd;
  d.Q = p.Q * dt;
  d.R = p.R * dt;
  d.discount = std::exp(-p.discount_rate * dt);
  label = fmt::format("DARE of the plant sampled with a zero-order hold at {} s, cost sum (x'Qx + u'Ru) dt{}", dt,
                      p.discount_rate > 0 ? fmt::format(", gamma = exp(-{} dt) = {:.10g}", p.discount_rate, d.discount)
                                          : std::string());
  return d;
}

double rel(const Mat& a, const Mat& b) { return (a - b).norm() / std::max(b.norm(), 1e-300); }

/// Bryson's scales read back from the cost: u_scale = diag(R)^-1/2, x_scale_i = Q_ii^-1/2; for a state
/// the cost does not weigh (Q_ii = 0), sqrt(G_ii), G = (A - B K0) G (A - B K0)^T + B diag(u_scale^2) B^T:
/// its RMS under K0 driven by probing of the inputs' scale. False (no scaling) when a scale is not
/// positive and finite.
bool learner_scales(const RiccatiProblem& q, const Mat& K0, Vec& x_scale, Vec& u_scale) {
  const Vec us = q.R.diagonal().cwiseSqrt().cwiseInverse();
  Vec xs = q.Q.diagonal();
  if (!(xs.minCoeff() > 0)) {
    // Where the cost does not weigh a state: its RMS under K0 and probing of the inputs' scale.
    const Mat Bu = q.B * us.asDiagonal();
    const auto G = solve_stein((q.A - q.B * K0).transpose(), Bu * Bu.transpose(), q.discount);
    if (!G || !G->allFinite()) return false;
    for (Eigen::Index i = 0; i < xs.size(); ++i) xs(i) = xs(i) > 0 ? 1.0 / std::sqrt(xs(i)) : std::sqrt(std::max(0.0, (*G)(i, i)));
  } else {
    xs = xs.cwiseSqrt().cwiseInverse();
  }
  if (!(xs.minCoeff() > 0) || !xs.allFinite() || !us.allFinite()) return false;
  x_scale = xs;
  u_scale = us;
  return true;
}

/// One learner on the problem it learns. It sees the plant only through data and is told B where its
/// method knows B. Discrete-time learners run in scaled coordinates (learner_scales; their data's resets
/// and probing drawn there) and every iterate is mapped back to the problem's.
LearnTrace run_learner(LearnAlgorithm a, const LearnProblem& lp, const RiccatiProblem& problem, bool continuous_plant,
                       const Mat& K0, const Vec& x0, std::uint64_t seed, Vec& x_scale, Vec& u_scale) {
  RiccatiProblem q = problem;
  Mat K0s = K0;
  Vec x0s = x0;
  if (!is_continuous(q) && lp.auto_scaling && learner_scales(q, K0, x_scale, u_scale)) {
    q.A = x_scale.cwiseInverse().asDiagonal() * q.A * x_scale.asDiagonal();
    q.B = x_scale.cwiseInverse().asDiagonal() * q.B * u_scale.asDiagonal();
    q.Q = x_scale.asDiagonal() * q.Q * x_scale.asDiagonal();
    q.R = u_scale.asDiagonal() * q.R * u_scale.asDiagonal();
    K0s = u_scale.cwiseInverse().asDiagonal() * K0 * x_scale.asDiagonal();
    x0s = x0.cwiseQuotient(x_scale);
  }
  const double alpha = is_continuous(q) ? q.discount_rate : 0.0;
  LinearPlant plant(is_continuous(q), q.A, q.B, alpha, is_continuous(q) ? lp.exploration : lp.probing, seed);
  if (!is_continuous(q)) plant.set_sample_time(continuous_plant ? lp.sample_time : 1.0);
  const LearnSettings& s = lp.settings;
  LearnTrace trace;
  switch (a) {
    case LearnAlgorithm::kActorCritic: trace = learn_actor_critic(plant, q.B, q.Q, q.R, q.discount, K0s, x0s, s); break;
    case LearnAlgorithm::kLsPi: trace = learn_least_squares_pi(plant, q.B, q.Q, q.R, q.discount, K0s, x0s, s, false); break;
    case LearnAlgorithm::kRlsPi: trace = learn_least_squares_pi(plant, q.B, q.Q, q.R, q.discount, K0s, x0s, s, true); break;
    case LearnAlgorithm::kQLearning: trace = learn_q(plant, q.Q, q.R, q.discount, K0s, x0s, s); break;
    case LearnAlgorithm::kIrl: trace = learn_irl(plant, q.B, q.Q, q.R, K0s, s); break;
    case LearnAlgorithm::kOffPolicy: trace = learn_off_policy(plant, q.Q, q.R, K0s, x0s, s); break;
  }
  if (x_scale.size())
    for (LearnIterate& it : trace.iterates) {
      it.K = u_scale.asDiagonal() * it.K * x_scale.cwiseInverse().asDiagonal();
      it.P = x_scale.cwiseInverse().asDiagonal() * it.P * x_scale.cwiseInverse().asDiagonal();
    }
  return trace;
}


}  // namespace

LearnJob run_learning(const LearnProblem& lp) {
  const RiccatiProblem& p = lp.plant;
  const auto n = p.A.rows(), m = p.B.cols();
  auto shape = [&](const Mat& M, Eigen::Index r, Eigen::Index c, const char* key) {
    if (M.rows() != r || M.cols() != c)
      throw InputError(fmt::format("{}: key '{}' is {}x{}, expected {}x{} (A is {}x{}, B has {} columns)", lp.name,
                                   key, M.rows(), M.cols(), r, c, p.A.rows(), p.A.cols(), m));
  };
  if (n == 0 || m == 0) throw InputError(fmt::format("{}: A and B must not be empty", lp.name));
  shape(p.A, n, n, "A");
  shape(p.B, n, m, "B");
  shape(p.Q, n, n, "Q");
  shape(p.R, m, m, "R");
  if (p.S.size() && !p.S.isZero()) throw InputError(fmt::format("{}: key 'S': the learners take S = 0", lp.name));
  if (lp.x0.size() && lp.x0.size() != n)
    throw InputError(fmt::format("{}: key 'x0' has {} entries, expected {}", lp.name, lp.x0.size(), n));
  if (Eigen::SelfAdjointEigenSolver<Mat>(p.R).eigenvalues().minCoeff() <= 0)
    throw InputError(fmt::format("{}: key 'R' is not positive definite", lp.name));
  if (is_continuous(p) && !(lp.sample_time > 0))
    throw InputError(fmt::format("{}: key 'sample_time' must be > 0, got {}", lp.name, lp.sample_time));

  LearnJob job;
  std::vector<LearnAlgorithm> algorithms = lp.algorithms;
  if (algorithms.empty()) algorithms.push_back(default_learn_algorithm(p.domain));
  const Vec x0 = lp.x0.size() ? lp.x0 : Vec::Ones(n);

  Mat K0 = lp.K0;
  if (K0.size()) {
    shape(K0, m, n, "initial_gain_K0");
  } else {
    std::string why;
    const auto K = stabilizing_gain(normalized(p), why);
    if (!K)
      throw InputError(fmt::format("{}: key 'initial_gain_K0' is missing and no stabilising gain could be computed "
                                   "({}): give one",
                                   lp.name, why));
    K0 = *K;
    job.notes.push_back(fmt::format("initial_gain_K0 not given: K0 computed from the model ({})",
                                    K0.isZero() ? "0, A is stable" : "Bass's method"));
  }

  std::uint64_t seed = lp.seed;
  for (const LearnAlgorithm a : algorithms) {
    LearnReport rep;
    rep.algorithm = a;
    const bool ct = learns_continuous_time(a);
    rep.problem = learner_problem(lp, ct, rep.problem_label);
    rep.K0 = K0;
    const double margin = stability_margin(rep.problem, K0);
    if (!(margin < 0))
      throw InputError(fmt::format("{}: key 'initial_gain_K0' does not stabilise the plant for {} ({} of A - B K0 "
                                   "is {:.6g}; policy iteration needs a stabilising start)",
                                   lp.name, to_string(a),
                                   is_continuous(rep.problem) ? "spectral abscissa (after discounting)"
                                                              : "spectral radius - 1 (after discounting)",
                                   margin));
    const int unknowns = learn_unknowns(a, static_cast<int>(n), static_cast<int>(m));
    if (lp.settings.samples > 0 && lp.settings.samples < unknowns)
      throw InputError(fmt::format("{}: key 'learn.samples' = {} is fewer than the {} unknowns of one {} regression",
                                   lp.name, lp.settings.samples, unknowns, to_string(a)));
    rep.reference = solve_riccati(rep.problem);
    rep.model_iterates = newton_iterates(rep.problem, K0, lp.settings.max_iterations);

    rep.trace = run_learner(a, lp, rep.problem, is_continuous(p), K0, x0, seed++, rep.x_scale, rep.u_scale);

    const bool have_ref = rep.reference.ok();
    for (size_t l = 0; l < rep.trace.iterates.size(); ++l) {
      const LearnIterate& it = rep.trace.iterates[l];
      IterateCheck c;
      if (have_ref) {
        c.rel_err_P = rel(it.P, rep.reference.X);
        c.rel_err_K = rel(it.K, rep.reference.K);
      }
      if (l < rep.model_iterates.size()) {
        c.rel_dev_P = rel(it.P, rep.model_iterates[l].X);
        c.rel_dev_K = rel(it.K, rep.model_iterates[l].K);
      }
      c.stabilizing = stability_margin(rep.problem, it.K) < 0;
      if (have_ref) {
        if (!rep.samples_to_1e3 && c.rel_err_P <= 1e-3) {
          rep.samples_to_1e3 = it.samples;
          rep.seconds_to_1e3 = it.seconds;
        }
        if (!rep.samples_to_1e8 && c.rel_err_P <= 1e-8) {
          rep.samples_to_1e8 = it.samples;
          rep.seconds_to_1e8 = it.seconds;
        }
      }
      rep.checks.push_back(c);
    }
    if (!rep.checks.empty()) {
      rep.rel_err_P = rep.checks.back().rel_err_P;
      rep.rel_err_K = rep.checks.back().rel_err_K;
    }
    if (!have_ref) {
      rep.outcome = LearnOutcome::kReferenceFailed;
      rep.verdict = fmt::format("no reference: the Riccati solution failed ({}: {})", to_string(rep.reference.status),
                                rep.reference.message);
    } else if (rep.trace.iterates.empty()) {
      rep.outcome = LearnOutcome::kNoIterate;
      rep.verdict = fmt::format("no iterate: {}", rep.trace.status_text());
    } else if (rep.rel_err_P <= 1e-8 && rep.rel_err_K <= 1e-8) {
      rep.ok = true;
      rep.outcome = LearnOutcome::kOk;
      rep.verdict = fmt::format("reached the Riccati solution: |P - P*|/|P*| = {:.2e}, |K - K*|/|K*| = {:.2e} after "
                                "{} iterations and {} samples",
                                rep.rel_err_P, rep.rel_err_K, rep.trace.iterates.size(), rep.trace.samples);
    } else {
      rep.verdict = fmt::format("did not reach the Riccati solution to 1e-8: |P - P*|/|P*| = {:.2e}, |K - K*|/|K*| = "
                                "{:.2e} ({})",
                                rep.rel_err_P, rep.rel_err_K, rep.trace.status_text());
    }
    if (!rep.trace.ok()) {
      rep.ok = false;
      if (rep.outcome == LearnOutcome::kOk) rep.outcome = LearnOutcome::kNotReached;
      rep.verdict += fmt::format("; the learner stopped: {}", rep.trace.status_text());
    }
    job.reports.push_back(std::move(rep));
  }
  return job;
}

LearnJob run_learning_on_data(const LearnProblem& lp, const RecordedData& d) {
  const RiccatiProblem& p = lp.plant;
  FLEXARM_CHECK(p.domain == TimeDomain::kDiscrete, "recorded data are learned in discrete time");
  const auto n = p.A.rows(), m = p.B.cols();
  if (d.X.rows() != n || d.Xn.rows() != n || d.U.rows() != m || d.X.cols() != d.U.cols() ||
      d.X.cols() != d.Xn.cols())
    throw InputError(fmt::format("{}: the data have {} states and {} inputs, the problem {} and {}", d.source,
                                 d.X.rows(), d.U.rows(), n, m));
  const int unknowns = learn_unknowns(LearnAlgorithm::kQLearning, static_cast<int>(n), static_cast<int>(m));
  if (d.X.cols() < std::max<Eigen::Index>(unknowns, n + m))
    throw InputError(fmt::format("{}: {} samples for the {} unknowns of the Q-function", d.source, d.X.cols(),
                                 unknowns));
  Mat K0 = lp.K0;
  if (K0.rows() != m || K0.cols() != n)
    throw InputError(fmt::format("{}: key 'initial_gain_K0' must be {}x{}", lp.name, m, n));
  LearnJob job;
  LearnReport rep;
  rep.algorithm = LearnAlgorithm::kQLearning;
  rep.problem = p;
  rep.problem_label = fmt::format("DARE of the nominal model ({}), and of the model identified from the same data",
                                  lp.name);
  rep.K0 = K0;
  rep.reference = solve_riccati(p);
  rep.model_iterates = newton_iterates(p, K0, lp.settings.max_iterations);
  // The second reference: least squares [A B] [X; U] = Xn.
  Mat Z(n + m, d.X.cols());
  Z << d.X, d.U;
  const Mat AB = Z.transpose().colPivHouseholderQr().solve(d.Xn.transpose()).transpose();
  rep.identified = true;
  rep.A_id = AB.leftCols(n);
  rep.B_id = AB.rightCols(m);
  rep.id_residual_rel = (d.Xn - AB * Z).norm() / std::max((d.Xn - d.X).norm(), 1e-300);
  RiccatiProblem idp = p;
  idp.A = rep.A_id;
  idp.B = rep.B_id;
  rep.identified_reference = solve_riccati(idp);
  rep.trace = learn_q_batch(d.X, d.U, d.Xn, p.Q, p.R, p.discount, K0, lp.settings);
  // Hewer from the same K0 on the nominal (physics) model and on the identified one: iterate l of the
  // learner against iterate l of each.
  const auto id_iterates = newton_iterates(idp, K0, lp.settings.max_iterations);
  for (size_t l = 0; l < rep.trace.iterates.size(); ++l) {
    const LearnIterate& it = rep.trace.iterates[l];
    IterateCheck c;
    if (rep.reference.ok()) {
      c.rel_err_P = rel(it.P, rep.reference.X);
      c.rel_err_K = rel(it.K, rep.reference.K);
    }
    if (l < rep.model_iterates.size()) {
      c.rel_dev_P = rel(it.P, rep.model_iterates[l].X);
      c.rel_dev_K = rel(it.K, rep.model_iterates[l].K);
    }
    if (l < id_iterates.size()) {
      c.rel_dev_P_identified = rel(it.P, id_iterates[l].X);
      c.rel_dev_K_identified = rel(it.K, id_iterates[l].K);
    }
    c.stabilizing = stability_margin(idp, it.K) < 0;
    rep.checks.push_back(c);
  }
  if (!rep.trace.iterates.empty()) {
    const LearnIterate& last = rep.trace.iterates.back();
    rep.rel_err_P = rep.checks.back().rel_err_P;
    rep.rel_err_K = rep.checks.back().rel_err_K;
    if (rep.identified_reference.ok()) {
      rep.rel_err_P_identified = rel(last.P, rep.identified_reference.X);
      rep.rel_err_K_identified = rel(last.K, rep.identified_reference.K);
    }
  }
  if (rep.trace.iterates.empty()) {
    rep.outcome = LearnOutcome::kNoIterate;
    rep.verdict = fmt::format("no iterate: {}", rep.trace.status_text());
  } else if (!rep.identified_reference.ok()) {
    rep.outcome = LearnOutcome::kReferenceFailed;
    rep.verdict = fmt::format("the identified model has no stabilising Riccati solution ({})",
                              rep.identified_reference.message);
  } else {
    rep.ok = rep.trace.ok() && rep.rel_err_K_identified <= 1e-3;
    rep.outcome = rep.ok ? LearnOutcome::kOk : LearnOutcome::kNotReached;
    rep.verdict = fmt::format(
        "learned K vs the identified model's K*: {:.2e} (P: {:.2e}); vs the nominal model's: {:.2e} (P: {:.2e}); "
        "the identified model has a one-step residual {:.3g} % of the increments",
        rep.rel_err_K_identified, rep.rel_err_P_identified, rep.rel_err_K, rep.rel_err_P, 100 * rep.id_residual_rel);
  }
  if (!rep.trace.ok()) rep.verdict += fmt::format("; the learner stopped: {}", rep.trace.status_text());
  job.reports.push_back(std::move(rep));
  return job;
}

}  // namespace flexarm
