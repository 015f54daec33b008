// Ipopt adapter (TNLP) for the P-form of the LQR / ARE. The only file that includes Ipopt headers.
#include "flexarm/riccati/ipopt_lqr.hpp"

#include <chrono>
#include <cmath>
#include <vector>

#include <coin/IpIpoptApplication.hpp>
#include <coin/IpSolveStatistics.hpp>
#include <coin/IpTNLP.hpp>
#include <fmt/format.h>

#include <Eigen/Eigenvalues>

namespace flexarm {
namespace {

using Ipopt::Index;
using Ipopt::Number;

struct Pair {
  int u, v;
};

class AreNlp final : public Ipopt::TNLP {
 public:
  AreNlp(const RiccatiProblem& p, Mat P0) : p_(p), n_(static_cast<int>(p.A.rows())), P0_(std::move(P0)) {
    for (int i = 0; i < n_; ++i)
      for (int j = i; j < n_; ++j) {
        idx_.push_back({i, j});
        basis_.push_back(i == j ? std::vector<Pair>{{i, i}} : std::vector<Pair>{{i, j}, {j, i}});
      }
    nv_ = static_cast<int>(idx_.size());
    if (p_.domain == TimeDomain::kContinuous) {
      const Eigen::LDLT<Mat> Rf(p_.R);
      At_ = p_.A - p_.B * Rf.solve(p_.S.transpose());
      Qt_ = p_.Q - p_.S * Rf.solve(p_.S.transpose());
      G_ = p_.B * Rf.solve(p_.B.transpose());
    }
  }

  Mat solution;
  Ipopt::SolverReturn status{Ipopt::UNASSIGNED};

  bool get_nlp_info(Index& n, Index& m, Index& nnz_jac, Index& nnz_h, IndexStyleEnum& style) override {
    n = nv_;
    m = nv_;
    nnz_jac = nv_ * nv_;
    nnz_h = nv_ * (nv_ + 1) / 2;
    style = TNLP::C_STYLE;
    return true;
  }
  bool get_bounds_info(Index n, Number* xl, Number* xu, Index m, Number* gl, Number* gu) override {
    for (Index i = 0; i < n; ++i) {
      xl[i] = -2e19;
      xu[i] = 2e19;
    }
    for (Index i = 0; i < m; ++i) gl[i] = gu[i] = 0.0;
    return true;
  }
  bool get_starting_point(Index, bool init_x, Number* x, bool, Number*, Number*, Index, bool, Number*) override {
    if (init_x)
      for (int k = 0; k < nv_; ++k) x[k] = P0_(idx_[static_cast<size_t>(k)].u, idx_[static_cast<size_t>(k)].v);
    return true;
  }
  bool eval_f(Index, const Number* x, bool, Number& f) override {
    f = 0.0;
    for (int k = 0; k < nv_; ++k)
      if (idx_[static_cast<size_t>(k)].u == idx_[static_cast<size_t>(k)].v) f -= x[k];
    return true;
  }
  bool eval_grad_f(Index, const Number*, bool, Number* g) override {
    for (int k = 0; k < nv_; ++k) g[k] = idx_[static_cast<size_t>(k)].u == idx_[static_cast<size_t>(k)].v ? -1.0 : 0.0;
    return true;
  }
  bool eval_g(Index, const Number* x, bool, Index, Number* g) override {
    const Mat F = residual(matrix(x));
    for (int k = 0; k < nv_; ++k) g[k] = F(idx_[static_cast<size_t>(k)].u, idx_[static_cast<size_t>(k)].v);
    return true;
  }
  bool eval_jac_g(Index, const Number* x, bool, Index, Index, Index* iRow, Index* jCol, Number* values) override {
    if (!values) {
      Index e = 0;
      for (int r = 0; r < nv_; ++r)
        for (int c = 0; c < nv_; ++c) {
          iRow[e] = r;
          jCol[e] = c;
          ++e;
        }
      return true;
    }
    prepare(matrix(x));
    Index e = 0;
    std::vector<Mat> d(static_cast<size_t>(nv_));
    for (int c = 0; c < nv_; ++c) d[static_cast<size_t>(c)] = first_derivative(c);
    for (int r = 0; r < nv_; ++r)
      for (int c = 0; c < nv_; ++c)
        values[e++] = d[static_cast<size_t>(c)](idx_[static_cast<size_t>(r)].u, idx_[static_cast<size_t>(r)].v);
    return true;
  }
  bool eval_h(Index, const Number* x, bool, Number, Index, const Number* lambda, bool, Index, Index* iRow, Index* jCol,
              Number* values) override {
    if (!values) {
      Index e = 0;
      for (int r = 0; r < nv_; ++r)
        for (int c = 0; c <= r; ++c) {
          iRow[e] = r;
          jCol[e] = c;
          ++e;
        }
      return true;
    }
    prepare(matrix(x));
    // Lambda as a symmetric matrix: sum_kl lambda_kl F_kl = <Ls, F> for symmetric F.
    Mat Ls = Mat::Zero(n_, n_);
    for (int k = 0; k < nv_; ++k) {
      const auto [u, v] = idx_[static_cast<size_t>(k)];
      if (u == v) {
        Ls(u, u) = lambda[k];
      } else {
        Ls(u, v) = Ls(v, u) = 0.5 * lambda[k];
      }
    }
    // H_{rc} = <Ls, d2F[E_r, E_c]> = -2 tr(Ls M_r N M_c^T) with the dense factors of each form.
    std::vector<Mat> left(static_cast<size_t>(nv_)), right(static_cast<size_t>(nv_));
    for (int k = 0; k < nv_; ++k) second_factors(k, left[static_cast<size_t>(k)], right[static_cast<size_t>(k)]);
    Index e = 0;
    for (int r = 0; r < nv_; ++r) {
      const Mat LsL = Ls * left[static_cast<size_t>(r)];
      for (int c = 0; c <= r; ++c) values[e++] = -2.0 * (LsL.array() * right[static_cast<size_t>(c)].array()).sum();
    }
    return true;
  }
  void finalize_solution(Ipopt::SolverReturn st, Index, const Number* x, const Number*, const Number*, Index,
                         const Number*, const Number*, Number, const Ipopt::IpoptData*,
                         Ipopt::IpoptCalculatedQuantities*) override {
    status = st;
    solution = matrix(x);
  }

 private:
  Mat matrix(const Number* x) const {
    Mat P(n_, n_);
    for (int k = 0; k < nv_; ++k) {
      const auto [u, v] = idx_[static_cast<size_t>(k)];
      P(u, v) = P(v, u) = x[k];
    }
    return P;
  }
  Mat residual(const Mat& P) const {
    if (p_.domain == TimeDomain::kContinuous) return Qt_ + At_.transpose() * P + P * At_ - P * G_ * P;
    const Mat F = p_.A.transpose() * P * p_.B + p_.S;
    const Mat W = p_.R + p_.B.transpose() * P * p_.B;
    return p_.A.transpose() * P * p_.A - P - F * W.ldlt().solve(F.transpose()) + p_.Q;
  }
  void prepare(const Mat& P) {
    if (p_.domain == TimeDomain::kContinuous) {
      Ac_ = At_ - G_ * P;
    } else {
      W_ = p_.R + p_.B.transpose() * P * p_.B;
      const Mat K = W_.ldlt().solve(p_.B.transpose() * P * p_.A + p_.S.transpose());
      Ac_ = p_.A - p_.B * K;
      Winv_ = W_.ldlt().solve(Mat::Identity(W_.rows(), W_.cols()));
    }
  }
  Mat basis_matrix(int k) const {
    Mat E = Mat::Zero(n_, n_);
    for (const auto& pr : basis_[static_cast<size_t>(k)]) E(pr.u, pr.v) = 1.0;
    return E;
  }
  Mat first_derivative(int k) const {
    const Mat E = basis_matrix(k);
    if (p_.domain == TimeDomain::kContinuous) return Ac_.transpose() * E + E * Ac_;
    return Ac_.transpose() * E * Ac_ - E;
  }
  // d2F[E_r, E_c] = -(M_r N M_c^T + M_c N M_r^T): continuous M = E, N = G; discrete M = Ac^T E B, N = W^-1.
  // <Ls, M_r N M_c^T + (r <-> c)> = 2 sum((Ls M_r N) .* M_c): left_r = M_r N, right_c = M_c.
  void second_factors(int k, Mat& left, Mat& right) const {
    const Mat E = basis_matrix(k);
    if (p_.domain == TimeDomain::kContinuous) {
      left = E * G_;
      right = E;
    } else {
      right = Ac_.transpose() * E * p_.B;
      left = right * Winv_;
    }
  }

  RiccatiProblem p_;
  int n_, nv_{0};
  Mat P0_, At_, Qt_, G_, Ac_, W_, Winv_;
  std::vector<Pair> idx_;
  std::vector<std::vector<Pair>> basis_;
};

}  // namespace

RiccatiResult solve_lqr_ipopt(const RiccatiProblem& in, const RiccatiOptions& opt) {
  const auto start = std::chrono::steady_clock::now();
  const RiccatiProblem p = normalized(in);
  RiccatiResult r;
  r.method = "ipopt-p";
  const int n = static_cast<int>(p.A.rows());
  auto done = [&] {
    r.time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return r;
  };
  if (n > 40) {
    r.status = RiccatiStatus::kInvalidInput;
    r.message = fmt::format("ipopt-p uses dense derivatives of n(n+1)/2 = {} unknowns; refused for n = {} > 40",
                            n * (n + 1) / 2, n);
    return done();
  }
  // A stabilising K0 and its value P0.
  Mat K0 = opt.K0;
  const bool cont = p.domain == TimeDomain::kContinuous;
  if (K0.size() == 0) {
    std::string why;
    const auto K = stabilizing_gain(p, why);
    if (!K) {
      r.status = RiccatiStatus::kInvalidInput;
      r.message = "ipopt-p: " + why;
      return done();
    }
    K0 = *K;
  }
  {
    const Mat Ac0 = p.A - p.B * K0;
    Eigen::EigenSolver<Mat> es(Ac0, false);
    const double tol = 1e-10 * (cont ? std::max(1.0, Ac0.norm()) : 1.0);  // stable beyond rounding
    const bool ok = cont ? (es.eigenvalues().real().array() < -tol).all()
                         : (es.eigenvalues().cwiseAbs().array() < 1 - tol).all();
    if (!ok) {
      r.status = RiccatiStatus::kInvalidInput;
      r.message = "ipopt-p needs a stabilising K0: the given K0 does not stabilise A - B K0";
      return done();
    }
  }
  const Mat Ac = p.A - p.B * K0;
  const Mat C = p.Q - p.S * K0 - K0.transpose() * p.S.transpose() + K0.transpose() * p.R * K0;
  const auto P0 = cont ? solve_lyapunov(Ac, C) : solve_stein_doubling(Ac, C);
  if (!P0) {
    r.status = RiccatiStatus::kNumericalFailure;
    r.message = "the Lyapunov/Stein equation of K0 could not be solved";
    return done();
  }
  Ipopt::SmartPtr<AreNlp> nlp = new AreNlp(p, *P0);
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
  app->Options()->SetIntegerValue("print_level", 0);
  app->Options()->SetStringValue("sb", "yes");
  app->Options()->SetNumericValue("tol", 1e-14);
  app->Options()->SetNumericValue("constr_viol_tol", 1e-14);
  app->Options()->SetIntegerValue("max_iter", 500);
  app->Options()->SetStringValue("hessian_approximation", "exact");
  if (app->Initialize("") != Ipopt::Solve_Succeeded) {
    r.status = RiccatiStatus::kNumericalFailure;
    r.message = "Ipopt could not be initialised";
    return done();
  }
  const Ipopt::ApplicationReturnStatus st = app->OptimizeTNLP(Ipopt::SmartPtr<Ipopt::TNLP>(GetRawPtr(nlp)));
  r.iterations = IsValid(app->Statistics()) ? app->Statistics()->IterationCount() : 0;
  if (nlp->solution.size() == 0) {
    r.status = RiccatiStatus::kNumericalFailure;
    r.message = fmt::format("Ipopt returned status {} without a solution", static_cast<int>(st));
    return done();
  }
  // Certify exactly as the direct methods do (with the stricter residual bound of an unrefined solution).
  const int iterations = r.iterations;
  certify_solution(p, nlp->solution, r, std::min(opt.residual_tol, 1e-12));
  r.method = "ipopt-p";
  r.iterations = iterations;
  estimate_forward_error(p, r);
  const bool solved = st == Ipopt::Solve_Succeeded || st == Ipopt::Solved_To_Acceptable_Level;
  if (!solved) {
    r.status = RiccatiStatus::kNotConverged;
    r.message = fmt::format("Ipopt status {} after {} iterations", static_cast<int>(st), r.iterations);
  } else if (!r.stabilizing) {
    r.status = RiccatiStatus::kNoStabilizingSolution;
    r.message = "Ipopt converged to a non-stabilising solution";
  } else if (r.status == RiccatiStatus::kLargeResidual) {
    // An interior-point solution is not refined: certify it only when the residual is small enough for a
    // 1e-9 agreement with the direct methods on a reasonably conditioned problem.
    r.message = fmt::format("Ipopt stopped at relative residual {:.3g} (> 1e-12: too inaccurate to certify)",
                            r.residual_rel);
  } else if (r.ok() && !(r.forward_error <= 1e-10)) {
    // A small residual does not make an accurate X on an ill-conditioned ARE (CAREX 2.4: residual 9e-16,
    // forward error 3e-9). Unrefined, the interior-point X is certified only to the 1e-9 agreement the
    // direct methods are held to, with a margin of 10.
    r.status = RiccatiStatus::kIllConditioned;
    r.message = fmt::format("Ipopt's X has relative residual {:.3g} but an estimated forward error {:.3g} (> 1e-10): "
                            "the ARE is too ill-conditioned to certify an unrefined solution",
                            r.residual_rel, r.forward_error);
  }
  r.diagnostics.push_back(fmt::format("Ipopt: {} iterations, status {}", r.iterations, static_cast<int>(st)));
  return done();
}

}  // namespace flexarm
