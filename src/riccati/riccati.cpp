// solve_riccati: the input checks, the discount transformation, the method (auto: refined Schur, refined QZ
// as the fallback), the choice among candidates and the diagnostics; the names of methods and statuses.
#include "flexarm/riccati/riccati.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <fmt/format.h>

#include "flexarm/core/error.hpp"
#include "riccati/riccati_internal.hpp"
#include "flexarm/riccati/ipopt_lqr.hpp"

namespace flexarm {

using namespace riccati_detail;
const char* to_string(RiccatiMethod m) {
  switch (m) {
    case RiccatiMethod::kAuto: return "auto";
    case RiccatiMethod::kSchur: return "schur";
    case RiccatiMethod::kQz: return "qz";
    case RiccatiMethod::kNewton: return "newton";
    case RiccatiMethod::kIpoptP: return "ipopt-p";
    case RiccatiMethod::kIpoptGain: return "ipopt-gain";
  }
  return "?";
}

std::optional<RiccatiMethod> parse_riccati_method(const std::string& s) {
  for (auto m : {RiccatiMethod::kAuto, RiccatiMethod::kSchur, RiccatiMethod::kQz, RiccatiMethod::kNewton,
                 RiccatiMethod::kIpoptP, RiccatiMethod::kIpoptGain})
    if (s == to_string(m)) return m;
  return std::nullopt;
}

const char* to_string(RiccatiStatus s) {
  switch (s) {
    case RiccatiStatus::kOk: return "ok";
    case RiccatiStatus::kInvalidInput: return "invalid_input";
    case RiccatiStatus::kRNotPositiveDefinite: return "R_not_positive_definite";
    case RiccatiStatus::kNotStabilizable: return "not_stabilizable";
    case RiccatiStatus::kBoundaryEigenvalues: return "boundary_eigenvalues";
    case RiccatiStatus::kNoStabilizingSolution: return "no_stabilizing_solution";
    case RiccatiStatus::kLargeResidual: return "large_residual";
    case RiccatiStatus::kNotConverged: return "not_converged";
    case RiccatiStatus::kNumericalFailure: return "numerical_failure";
    case RiccatiStatus::kIllConditioned: return "ill_conditioned";
  }
  return "?";
}

std::string method_label(const RiccatiResult& r) {
  return std::string(to_string(r.method)) + (r.newton_refined ? "+newton" : "");
}

RiccatiProblem normalized(const RiccatiProblem& in) {
  RiccatiProblem p = in;
  const auto n = p.A.rows(), m = p.B.cols();
  if (p.S.size() == 0) p.S = Mat::Zero(n, m);
  if (is_continuous(p)) {
    p.A -= 0.5 * p.discount_rate * Mat::Identity(n, n);
  } else {
    p.A *= std::sqrt(p.discount);
    p.B *= std::sqrt(p.discount);
  }
  p.discount_rate = 0.0;
  p.discount = 1.0;
  return p;
}

std::string invalid_riccati_problem(const RiccatiProblem& in) {
  const auto n = in.A.rows(), m = in.B.cols();
  if (n == 0 || m == 0) return "empty problem";
  auto shape = [&](const Mat& M, Eigen::Index r, Eigen::Index c, const char* name) {
    if (M.rows() != r || M.cols() != c)
      return fmt::format("{} is {}x{}, expected {}x{}", name, M.rows(), M.cols(), r, c);
    if (!M.allFinite()) return fmt::format("{} has non-finite entries", name);
    // Beyond 1e100 the products of the Hamiltonian / symplectic pencil (B R^-1 B^T, A^T X A) and LAPACK's
    // balancing overflow: say so instead of reporting whatever the NaNs turn into.
    if (M.size() && M.cwiseAbs().maxCoeff() > 1e100)
      return fmt::format("{} has an entry of magnitude {:.3g}, beyond the 1e100 flexarm accepts (scale the problem)",
                         name, M.cwiseAbs().maxCoeff());
    return std::string();
  };
  auto symmetric = [](const Mat& M, const char* name) {
    if (M.rows() == M.cols() && (M - M.transpose()).cwiseAbs().maxCoeff() > 1e-10 * std::max(1.0, M.cwiseAbs().maxCoeff()))
      return fmt::format("{} is not symmetric (largest |{}(i,j) - {}(j,i)| = {:.3g})", name, name, name,
                         (M - M.transpose()).cwiseAbs().maxCoeff());
    return std::string();
  };
  for (const auto& why : {shape(in.A, n, n, "A"), shape(in.B, n, m, "B"), shape(in.Q, n, n, "Q"),
                          shape(in.R, m, m, "R"), in.S.size() ? shape(in.S, n, m, "S") : std::string(),
                          symmetric(in.Q, "Q"), symmetric(in.R, "R")})
    if (!why.empty()) return why;
  if (!(in.discount > 0 && in.discount <= 1) || !(std::isfinite(in.discount_rate) && in.discount_rate >= 0))
    return "discount must be in (0, 1] and discount_rate finite and >= 0";
  return {};
}

namespace {

/// Why no stabilising solution was found: not stabilisable, a sufficient condition that fails (an
/// indefinite Q, or a mode on the boundary that Q does not see), or — where theory guarantees a
/// stabilising solution — a numerical failure, never "no stabilising solution".
void explain_failure(const RiccatiProblem& p, RiccatiResult& r) {
  RiccatiStatus s2;
  std::string w2;
  const auto d2 = stabilizability(p, s2, w2);
  r.diagnostics.insert(r.diagnostics.end(), d2.begin(), d2.end());
  if (s2 != RiccatiStatus::kOk) {
    r.status = s2;
    r.message = w2;
  } else if (const auto why_not = existence_not_guaranteed(p)) {
    r.diagnostics.push_back("the sufficient conditions for a stabilising solution fail: " + *why_not);
  } else if (r.status == RiccatiStatus::kNoStabilizingSolution || r.status == RiccatiStatus::kBoundaryEigenvalues) {
    r.status = RiccatiStatus::kNumericalFailure;
    r.message = fmt::format("a stabilising solution exists (R > 0, Q - S R^-1 S^T >= 0, (A, B) stabilisable, no "
                            "unobservable mode on the boundary) but {} did not compute it ({}){}",
                            method_label(r), r.message.empty() ? to_string(r.status) : r.message,
                            r.condition > 0 ? fmt::format("; the subspace basis U11 has condition {:.3g}: too "
                                                          "ill-conditioned for this method in double precision",
                                                          r.condition)
                                            : std::string());
  }
}

/// Newton (Kleinman / Hewer) from the given K0 or a computed stabilising one, certified.
RiccatiResult solve_newton(const RiccatiProblem& p, const RiccatiOptions& opt) {
  RiccatiResult r;
  r.method = RiccatiMethod::kNewton;
  std::string why;
  std::optional<Mat> K0 = opt.K0.size() ? std::optional<Mat>(opt.K0) : stabilizing_gain(p, why);
  if (!K0) {
    r.status = RiccatiStatus::kInvalidInput;
    r.message = why;
    return r;
  }
  if (!clearly_stable(p, p.A - p.B * *K0)) {
    r.status = RiccatiStatus::kInvalidInput;
    r.message = "K0 does not stabilise A - B K0";
    return r;
  }
  const auto it = newton_iterates(p, *K0, opt.max_newton);
  if (it.empty()) {
    r.status = RiccatiStatus::kNumericalFailure;
    r.message = "the first Lyapunov/Stein equation could not be solved";
    return r;
  }
  certify_solution(p, it.back().X, r, opt.residual_tol);
  estimate_forward_error(p, r);
  r.iterations = static_cast<int>(it.size());
  // Not converged (the gain still moving after max_newton steps) is the diagnosis, whatever the last
  // iterate certifies as (CAREX 2.8: margin 5e-13, Kleinman stalls on near-singular Lyapunov equations).
  if (static_cast<int>(it.size()) == opt.max_newton && it.size() >= 2 &&
      (it.back().K - it[it.size() - 2].K).norm() > 1e-10 * it.back().K.norm()) {
    r.status = RiccatiStatus::kNotConverged;
    r.message = fmt::format("Newton did not converge in {} iterations (last iterate: residual {:.3g}, {})",
                            opt.max_newton, r.residual_rel, r.stabilizing ? "stabilising" : "not stabilising");
  }
  return r;
}

/// The candidates of the method asked for. The direct methods run on the cost-scaled problem (SB02MD's
/// SCAL = 'G' idea, exact for both equations): Q, R, S divided by s = sqrt(||Q|| ||R||) / ||B|| balance
/// the Hamiltonian's Q and G blocks; X = s X_s, K unchanged; then refined and certified on the problem.
std::vector<RiccatiResult> candidates(const RiccatiProblem& p, const RiccatiOptions& opt) {
  const int refine_steps = opt.refine ? std::min(opt.max_newton, 6) : 0;
  std::vector<RiccatiResult> out;
  RiccatiProblem ps = p;
  double cost_scale = 1.0;
  if (opt.scale) {
    const double nq = p.Q.norm(), nr = p.R.norm(), nb = p.B.norm();
    if (nq > 0 && nr > 0 && nb > 0) cost_scale = std::sqrt(nq * nr) / nb;
    ps.Q /= cost_scale;
    ps.R /= cost_scale;
    ps.S /= cost_scale;
  }
  auto run_direct = [&](DirectSolution d) {
    if (d.X.size()) d.X *= cost_scale;
    out.push_back(refine_and_certify(p, std::move(d), refine_steps, opt.residual_tol));
  };
  switch (opt.method) {
    case RiccatiMethod::kSchur: run_direct(schur_method(ps)); break;
    case RiccatiMethod::kQz: run_direct(qz_method(ps)); break;
    case RiccatiMethod::kNewton: out.push_back(solve_newton(p, opt)); break;
    case RiccatiMethod::kIpoptP: out.push_back(solve_lqr_ipopt(p, opt, IpoptForm::kP)); break;
    case RiccatiMethod::kIpoptGain: out.push_back(solve_lqr_ipopt(p, opt, IpoptForm::kGain)); break;
    case RiccatiMethod::kAuto:
      // Measured on CAREX/DAREX: the refined Schur solution meets the accuracy goal wherever it applies
      // and is the faster one; QZ runs when Schur does not apply (singular R, singular A in discrete
      // time) or its result is not certified.
      run_direct(schur_method(ps));
      if (!out.back().ok()) run_direct(qz_method(ps));
      break;
  }
  return out;
}

/// Existence is said only of a certified X (or by the sufficient conditions): a stabilising but
/// uncertified X proves nothing (a Hamiltonian with every eigenvalue on the axis has no stabilising
/// solution, yet its computed X can be stabilising with a large residual).
void judge_existence(const RiccatiProblem& p, RiccatiResult& best, std::vector<std::string>& diag) {
  if (best.ok()) diag.push_back("(A, B) stabilisable, and X certified: a stabilising solution exists");
  if (best.ok() && best.near_boundary) {
    if (const auto why_not = existence_not_guaranteed(p)) {
      best.status = RiccatiStatus::kBoundaryEigenvalues;
      best.message = fmt::format(
          "stabilising solution not certified: the closed loop has an eigenvalue {:.2g} from the {}, within the "
          "first-order uncertainty of the computed X, and nothing guarantees that a stabilising solution exists ({}); the computed X may be the "
          "marginally stabilising one",
          best.boundary_distance, is_continuous(p) ? "imaginary axis" : "unit circle", *why_not);
    } else {
      diag.push_back("a stabilising solution exists (R > 0, Q - S R^-1 S^T >= 0, (A, B) stabilisable, no "
                     "unobservable mode on the boundary): the small stability margin is genuine");
    }
  }
  if (best.near_boundary)
    diag.push_back(fmt::format("warning: a closed-loop eigenvalue lies {:.2g} from the {}: stability not certain at "
                               "working precision",
                               best.boundary_distance, is_continuous(p) ? "imaginary axis" : "unit circle"));
}

}  // namespace

RiccatiResult solve_riccati(const RiccatiProblem& in, const RiccatiOptions& opt) {
  const auto start = std::chrono::steady_clock::now();
  RiccatiResult best;
  auto finish = [&](RiccatiResult r) {
    r.time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return r;
  };
  if (const std::string why = invalid_riccati_problem(in); !why.empty()) {
    best.status = RiccatiStatus::kInvalidInput;
    best.message = why;
    return finish(best);
  }
  const RiccatiProblem p = normalized(in);
  RiccatiStatus st;
  std::string why;
  auto diag = diagnose(p, st, why);
  if (st != RiccatiStatus::kOk) {
    best.status = st;
    best.message = why;
    best.diagnostics = diag;
    return finish(best);
  }
  const std::vector<RiccatiResult> tried = candidates(p, opt);
  // Keep the best certified candidate: ok first, then stabilising, then the smallest residual.
  auto rank = [](const RiccatiResult& r) { return r.ok() ? 0 : r.stabilizing ? 1 : 2; };
  best = tried.front();
  for (const auto& c : tried)
    if (rank(c) < rank(best) || (rank(c) == rank(best) && c.residual_rel < best.residual_rel)) best = c;
  if (opt.method == RiccatiMethod::kAuto) {
    std::string list;
    for (const auto& c : tried)
      list += fmt::format("{}{}: {} (residual {:.2g})", list.empty() ? "" : "; ", method_label(c), to_string(c.status),
                          c.residual_rel);
    diag.push_back("auto tried " + list);
  }
  judge_existence(p, best, diag);
  diag.insert(diag.end(), best.diagnostics.begin(), best.diagnostics.end());  // the method's own
  best.diagnostics = diag;
  if (!best.ok() && !best.stabilizing) explain_failure(p, best);
  return finish(best);
}

}  // namespace flexarm
