// Ipopt adapter (TNLP) for the P-form of the LQR / ARE. The only file that includes Ipopt headers.
#include "flexarm/riccati/ipopt_lqr.hpp"

#include "riccati/riccati_internal.hpp"

#include <chrono>
#include <cmath>
#include <optional>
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

/// What both formulations share: free variables, equality constraints g(x) = 0, dense Jacobian and
/// Hessian (lower triangle) structures, and the multipliers of the upper-triangle constraints of a
/// symmetric matrix equation as one symmetric matrix.
class EqualityNlp : public Ipopt::TNLP {
 public:
  bool get_bounds_info(Index n, Number* xl, Number* xu, Index m, Number* gl, Number* gu) override {
    for (Index i = 0; i < n; ++i) {
      xl[i] = -2e19;
      xu[i] = 2e19;
    }
    for (Index i = 0; i < m; ++i) gl[i] = gu[i] = 0.0;
    return true;
  }

 protected:
  static void dense_structure(Index rows, Index cols, Index* iRow, Index* jCol) {
    Index e = 0;
    for (Index r = 0; r < rows; ++r)
      for (Index c = 0; c < cols; ++c) {
        iRow[e] = r;
        jCol[e] = c;
        ++e;
      }
  }
  static void lower_triangle_structure(Index n, Index* iRow, Index* jCol) {
    Index e = 0;
    for (Index r = 0; r < n; ++r)
      for (Index c = 0; c <= r; ++c) {
        iRow[e] = r;
        jCol[e] = c;
        ++e;
      }
  }
  /// sum_k lambda_k F(u_k, v_k) over the upper triangle = <Lambda, F> for a symmetric F.
  static Mat symmetric_multipliers(const std::vector<Pair>& idx, const Number* lambda, int n) {
    Mat L = Mat::Zero(n, n);
    for (size_t k = 0; k < idx.size(); ++k) {
      const auto [u, v] = idx[k];
      if (u == v) {
        L(u, u) = lambda[k];
      } else {
        L(u, v) = L(v, u) = 0.5 * lambda[k];
      }
    }
    return L;
  }
};

class AreNlp final : public EqualityNlp {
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

  bool get_nlp_info(Index& n, Index& m, Index& nnz_jac, Index& nnz_h, IndexStyleEnum& style) override {
    n = nv_;
    m = nv_;
    nnz_jac = nv_ * nv_;
    nnz_h = nv_ * (nv_ + 1) / 2;
    style = TNLP::C_STYLE;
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
      dense_structure(nv_, nv_, iRow, jCol);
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
      lower_triangle_structure(nv_, iRow, jCol);
      return true;
    }
    prepare(matrix(x));
    const Mat Ls = symmetric_multipliers(idx_, lambda, n_);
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
  void finalize_solution(Ipopt::SolverReturn, Index, const Number* x, const Number*, const Number*, Index,
                         const Number*, const Number*, Number, const Ipopt::IpoptData*,
                         Ipopt::IpoptCalculatedQuantities*) override {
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

/// Gain form: minimise tr(P Sigma0) over (K, L), P = L L^T (L lower triangular), subject to the
/// closed-loop Lyapunov / Stein equation F(K, P) = 0,
///   continuous: F = Ac^T P + P Ac + Q + K^T R K - S K - K^T S^T,      Ac = A - B K,
///   discrete:   F = Ac^T P Ac - P + Q + K^T R K - S K - K^T S^T.
/// With Q - S R^-1 S^T > 0, P >= 0 solving F = 0 forces Ac stable (Lyapunov's theorem), so the feasible
/// set is the set of stabilising gains and the minimum is the LQR gain for every Sigma0 > 0. (With P
/// free instead of L L^T the problem is unbounded below: Ipopt walks to non-stabilising K.)
/// Exact derivatives, Lambda the symmetric multiplier matrix (<Lambda, F> = sum_{i<=j} lambda_ij F_ij):
///   dF/dK[E_ab] = E_ba G + G^T E_ab,  G = R K - S^T - B^T P (continuous), R K - S^T - B^T P Ac (discrete)
///   dF/dP[D] = Ac^T D + D Ac (continuous), Ac^T D Ac - D (discrete), dP/dL[E_cd] = e_c l_d^T + l_d e_c^T
///   H_KK[(a,b),(c,d)] = 2 Rk_ac Lambda_db,  Rk = R (continuous), R + B^T P B (discrete)
///   H_KL[(a,b),(c,d)] = -2 (B^T dP Gamma)_ab = -2 (B_ca (Gamma^T l_d)_b + (B^T l_d)_a Gamma_cb),
///                       Gamma = Lambda (continuous), Ac Lambda (discrete)
///   H_LL[(c,d),(e,f)] = 2 delta_df (sigma Sigma0 + N)_ec,  N = Lambda Ac^T + Ac Lambda (continuous),
///                       Ac Lambda Ac^T - Lambda (discrete).
class GainNlp final : public EqualityNlp {
 public:
  GainNlp(const RiccatiProblem& p, const Mat& K0, const Mat& L0, Mat Sigma0)
      : p_(p), n_(static_cast<int>(p.A.rows())), m_(static_cast<int>(p.B.cols())), K0_(K0), L0_(L0),
        Sigma_(std::move(Sigma0)) {
    for (int i = 0; i < n_; ++i)
      for (int j = i; j < n_; ++j) con_.push_back({i, j});
    for (int d = 0; d < n_; ++d)
      for (int c = d; c < n_; ++c) lidx_.push_back({c, d});
    nk_ = m_ * n_;
    nl_ = static_cast<int>(lidx_.size());
    nc_ = static_cast<int>(con_.size());
  }

  Mat K, P;

  bool get_nlp_info(Index& n, Index& m, Index& nnz_jac, Index& nnz_h, IndexStyleEnum& style) override {
    n = nk_ + nl_;
    m = nc_;
    nnz_jac = nc_ * n;
    nnz_h = n * (n + 1) / 2;
    style = TNLP::C_STYLE;
    return true;
  }
  bool get_starting_point(Index, bool init_x, Number* x, bool, Number*, Number*, Index, bool, Number*) override {
    if (!init_x) return true;
    for (int b = 0; b < n_; ++b)
      for (int a = 0; a < m_; ++a) x[a + m_ * b] = K0_(a, b);
    for (int k = 0; k < nl_; ++k) x[nk_ + k] = L0_(lidx_[static_cast<size_t>(k)].u, lidx_[static_cast<size_t>(k)].v);
    return true;
  }
  bool eval_f(Index, const Number* x, bool, Number& f) override {
    const Mat L = lower(x);
    f = (L.transpose() * Sigma_ * L).trace();
    return true;
  }
  bool eval_grad_f(Index, const Number* x, bool, Number* g) override {
    const Mat SL = 2.0 * Sigma_ * lower(x);
    for (int k = 0; k < nk_; ++k) g[k] = 0.0;
    for (int k = 0; k < nl_; ++k) g[nk_ + k] = SL(lidx_[static_cast<size_t>(k)].u, lidx_[static_cast<size_t>(k)].v);
    return true;
  }
  bool eval_g(Index, const Number* x, bool, Index, Number* g) override {
    prepare(x);
    const Mat F = lyapunov_operator(P_) + cost_K();
    for (int k = 0; k < nc_; ++k) g[k] = F(con_[static_cast<size_t>(k)].u, con_[static_cast<size_t>(k)].v);
    return true;
  }
  bool eval_jac_g(Index nv, const Number* x, bool, Index, Index, Index* iRow, Index* jCol, Number* values) override {
    if (!values) {
      dense_structure(nc_, nv, iRow, jCol);
      return true;
    }
    prepare(x);
    const Mat G = gradient_factor();
    Mat J(nc_, nv);
    for (int b = 0; b < n_; ++b)
      for (int a = 0; a < m_; ++a)
        for (int r = 0; r < nc_; ++r) {
          const auto [i, j] = con_[static_cast<size_t>(r)];
          J(r, a + m_ * b) = (i == b ? G(a, j) : 0.0) + (j == b ? G(a, i) : 0.0);
        }
    for (int k = 0; k < nl_; ++k) {
      const Mat F = lyapunov_operator(dP(k));
      for (int r = 0; r < nc_; ++r) J(r, nk_ + k) = F(con_[static_cast<size_t>(r)].u, con_[static_cast<size_t>(r)].v);
    }
    Index e = 0;
    for (int r = 0; r < nc_; ++r)
      for (int c = 0; c < nv; ++c) values[e++] = J(r, c);
    return true;
  }
  bool eval_h(Index nv, const Number* x, bool, Number sigma, Index, const Number* lambda, bool, Index, Index* iRow,
              Index* jCol, Number* values) override {
    if (!values) {
      lower_triangle_structure(nv, iRow, jCol);
      return true;
    }
    prepare(x);
    const Mat Lam = symmetric_multipliers(con_, lambda, n_);
    const bool cont = p_.domain == TimeDomain::kContinuous;
    const Mat Rk = cont ? p_.R : Mat(p_.R + p_.B.transpose() * P_ * p_.B);
    const Mat Gam = cont ? Lam : Mat(Ac_ * Lam);
    const Mat N = cont ? Mat(Lam * Ac_.transpose() + Ac_ * Lam) : Mat(Ac_ * Lam * Ac_.transpose() - Lam);
    const Mat GL = Gam.transpose() * L_, BL = p_.B.transpose() * L_;
    Mat H = Mat::Zero(nv, nv);
    for (int b = 0; b < n_; ++b)
      for (int a = 0; a < m_; ++a) {
        const int r = a + m_ * b;
        for (int d = 0; d < n_; ++d)
          for (int c = 0; c < m_; ++c) H(r, c + m_ * d) = 2.0 * Rk(a, c) * Lam(d, b);
        for (int k = 0; k < nl_; ++k) {
          const auto [cc, dd] = lidx_[static_cast<size_t>(k)];
          H(nk_ + k, r) = -2.0 * (p_.B(cc, a) * GL(b, dd) + BL(a, dd) * Gam(cc, b));
        }
      }
    for (int k1 = 0; k1 < nl_; ++k1)
      for (int k2 = 0; k2 <= k1; ++k2) {
        const auto [c, d] = lidx_[static_cast<size_t>(k2)];
        const auto [e, f] = lidx_[static_cast<size_t>(k1)];
        if (d == f) H(nk_ + k1, nk_ + k2) = 2.0 * (sigma * Sigma_(e, c) + N(e, c));
      }
    Index e = 0;
    for (int r = 0; r < nv; ++r)
      for (int c = 0; c <= r; ++c) values[e++] = H(r, c);
    return true;
  }
  void finalize_solution(Ipopt::SolverReturn, Index, const Number* x, const Number*, const Number*, Index,
                         const Number*, const Number*, Number, const Ipopt::IpoptData*,
                         Ipopt::IpoptCalculatedQuantities*) override {
    prepare(x);
    K = K_;
    P = P_;
  }

 private:
  Mat lower(const Number* x) const {
    Mat L = Mat::Zero(n_, n_);
    for (int k = 0; k < nl_; ++k) L(lidx_[static_cast<size_t>(k)].u, lidx_[static_cast<size_t>(k)].v) = x[nk_ + k];
    return L;
  }
  void prepare(const Number* x) {
    K_.resize(m_, n_);
    for (int b = 0; b < n_; ++b)
      for (int a = 0; a < m_; ++a) K_(a, b) = x[a + m_ * b];
    L_ = lower(x);
    P_ = L_ * L_.transpose();
    Ac_ = p_.A - p_.B * K_;
  }
  Mat lyapunov_operator(const Mat& D) const {
    if (p_.domain == TimeDomain::kContinuous) return Ac_.transpose() * D + D * Ac_;
    return Ac_.transpose() * D * Ac_ - D;
  }
  Mat cost_K() const {
    const Mat SK = p_.S * K_;
    return p_.Q + K_.transpose() * p_.R * K_ - SK - SK.transpose();
  }
  Mat gradient_factor() const {
    const Mat base = p_.R * K_ - p_.S.transpose();
    if (p_.domain == TimeDomain::kContinuous) return base - p_.B.transpose() * P_;
    return base - p_.B.transpose() * P_ * Ac_;
  }
  Mat dP(int k) const {
    const auto [c, d] = lidx_[static_cast<size_t>(k)];
    Mat D = Mat::Zero(n_, n_);
    D.row(c) += L_.col(d).transpose();
    D.col(c) += L_.col(d);
    return D;
  }

  RiccatiProblem p_;
  int n_, m_, nk_{0}, nl_{0}, nc_{0};
  Mat K0_, L0_, Sigma_, K_, L_, P_, Ac_;
  std::vector<Pair> con_, lidx_;
};

}  // namespace

namespace {

/// Runs Ipopt on the TNLP with the project's settings; returns its status and iteration count.
/// The gain form uses Ipopt's adaptive barrier update: measured on CAREX/DAREX (n <= 12), the monotone
/// one takes a first step out of the stabilising set from Bass's K0 and reports local infeasibility
/// (CAREX 4.3), or runs out of iterations, more often.
/// `max_cpu_s` bounds the run (an n = 30 gain-form problem ran for minutes): it then ends as
/// not_converged, naming the bound.
Ipopt::ApplicationReturnStatus run_ipopt(Ipopt::TNLP* nlp, int& iterations, bool& initialised, bool adaptive_mu,
                                         double max_cpu_s, bool exact_hessian = true) {
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
  app->Options()->SetIntegerValue("print_level", 0);
  app->Options()->SetStringValue("sb", "yes");
  app->Options()->SetNumericValue("tol", 1e-14);
  app->Options()->SetNumericValue("constr_viol_tol", 1e-14);
  app->Options()->SetIntegerValue("max_iter", 500);
  app->Options()->SetNumericValue("max_cpu_time", max_cpu_s);
  app->Options()->SetStringValue("hessian_approximation", exact_hessian ? "exact" : "limited-memory");
  if (adaptive_mu) app->Options()->SetStringValue("mu_strategy", "adaptive");
  initialised = app->Initialize("") == Ipopt::Solve_Succeeded;
  if (!initialised) return Ipopt::Internal_Error;
  const Ipopt::ApplicationReturnStatus st = app->OptimizeTNLP(Ipopt::SmartPtr<Ipopt::TNLP>(nlp));
  iterations = IsValid(app->Statistics()) ? app->Statistics()->IterationCount() : 0;
  return st;
}

/// A stabilising K0 (the given one or Bass / discount continuation), checked beyond rounding; empty with
/// r's status and message set when there is none.
std::optional<Mat> stabilising_start(const RiccatiProblem& p, const RiccatiOptions& opt, const std::string& name,
                                     RiccatiResult& r) {
  Mat K0 = opt.K0;
  const bool cont = p.domain == TimeDomain::kContinuous;
  if (K0.size() == 0) {
    std::string why;
    const auto K = stabilizing_gain(p, why);
    if (!K) {
      r.status = RiccatiStatus::kInvalidInput;
      r.message = name + ": " + why;
      return std::nullopt;
    }
    K0 = *K;
  }
  const Mat Ac0 = p.A - p.B * K0;
  Eigen::EigenSolver<Mat> es(Ac0, false);
  const double tol = 1e-10 * (cont ? std::max(1.0, Ac0.norm()) : 1.0);  // stable beyond rounding
  const bool ok = cont ? (es.eigenvalues().real().array() < -tol).all() : (es.eigenvalues().cwiseAbs().array() < 1 - tol).all();
  if (!ok) {
    r.status = RiccatiStatus::kInvalidInput;
    r.message = name + " needs a stabilising K0: the given K0 does not stabilise A - B K0";
    return std::nullopt;
  }
  return K0;
}

bool ipopt_solved(Ipopt::ApplicationReturnStatus st) {
  return st == Ipopt::Solve_Succeeded || st == Ipopt::Solved_To_Acceptable_Level;
}

/// The gain form from (K0, L0 = chol(P0)). The problem is non-convex in (K, L): from a far K0 the
/// exact-Hessian steps can leave the set of stabilising gains, where P = L L^T >= 0 is infeasible, and
/// Ipopt ends in local infeasibility (the double integrator from Bass's K0: status 2 after 111
/// iterations). Then a second run from the same start with Ipopt's limited-memory (positive-definite)
/// Hessian, whose shorter steps stay inside (the double integrator: 12 iterations; docs/RICCATI.md).
Mat solve_gain_form(const RiccatiProblem& p, const Mat& K0, const Eigen::LLT<Mat>& llt, const RiccatiOptions& opt,
                    RiccatiResult& r, Ipopt::ApplicationReturnStatus& st, bool& initialised) {
  const auto n = p.A.rows();
  Ipopt::SmartPtr<GainNlp> nlp = new GainNlp(p, K0, llt.matrixL(), Mat::Identity(n, n));
  st = run_ipopt(GetRawPtr(nlp), r.iterations, initialised, true, opt.ipopt_max_cpu_s);
  Mat X = nlp->P;
  if (initialised && !ipopt_solved(st)) {
    int it2 = 0;
    bool init2 = false;
    Ipopt::SmartPtr<GainNlp> nlp2 = new GainNlp(p, K0, llt.matrixL(), Mat::Identity(n, n));
    const auto st2 = run_ipopt(GetRawPtr(nlp2), it2, init2, true, opt.ipopt_max_cpu_s, false);
    r.diagnostics.push_back(fmt::format("Ipopt with the exact Hessian: status {} after {} iterations; rerun with "
                                        "the limited-memory Hessian: status {} after {} iterations",
                                        static_cast<int>(st), r.iterations, static_cast<int>(st2), it2));
    r.iterations += it2;
    if (init2 && ipopt_solved(st2)) {
      st = st2;
      X = nlp2->P;
    }
  }
  return X;
}

/// The status of a certified interior-point X. "Search direction too small" means Ipopt's own test
/// cannot be met at working precision; the certification (residual <= 1e-12, stabilising, forward error
/// <= 1e-10) decides instead.
void judge_ipopt_solution(Ipopt::ApplicationReturnStatus st, const RiccatiOptions& opt, RiccatiResult& r) {
  const bool solved = ipopt_solved(st) || st == Ipopt::Search_Direction_Becomes_Too_Small;
  if (!solved) {
    r.status = RiccatiStatus::kNotConverged;
    r.message = fmt::format("Ipopt status {} after {} iterations{}", static_cast<int>(st), r.iterations,
                            st == Ipopt::Maximum_CpuTime_Exceeded
                                ? fmt::format(" (its CPU-time bound, {} s a run, was reached)", opt.ipopt_max_cpu_s)
                                : "");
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
}

}  // namespace

RiccatiResult solve_lqr_ipopt(const RiccatiProblem& in, const RiccatiOptions& opt, IpoptForm form) {
  const auto start = std::chrono::steady_clock::now();
  const RiccatiProblem p = normalized(in);
  RiccatiResult r;
  const RiccatiMethod method = form == IpoptForm::kP ? RiccatiMethod::kIpoptP : RiccatiMethod::kIpoptGain;
  r.method = method;
  const std::string name = to_string(method);
  const int n = static_cast<int>(p.A.rows());
  auto done = [&] {
    r.time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return r;
  };
  const int unknowns = form == IpoptForm::kP ? n * (n + 1) / 2 : n * (n + 1) / 2 + n * static_cast<int>(p.B.cols());
  if (n > 40) {
    r.status = RiccatiStatus::kInvalidInput;
    r.message = fmt::format("{} uses dense derivatives of {} unknowns; refused for n = {} > 40", name, unknowns, n);
    return done();
  }
  const auto K0 = stabilising_start(p, opt, name, r);
  if (!K0) return done();
  // Its value P0.
  const Mat Ac = p.A - p.B * *K0;
  const Mat C = p.Q - p.S * *K0 - K0->transpose() * p.S.transpose() + K0->transpose() * p.R * *K0;
  const auto P0 = solve_closed_loop_equation(p, Ac, C);
  if (!P0) {
    r.status = RiccatiStatus::kNumericalFailure;
    r.message = "the Lyapunov/Stein equation of K0 could not be solved";
    return done();
  }
  bool initialised = false;
  Ipopt::ApplicationReturnStatus st;
  Mat X;
  if (form == IpoptForm::kP) {
    Ipopt::SmartPtr<AreNlp> nlp = new AreNlp(p, *P0);
    st = run_ipopt(GetRawPtr(nlp), r.iterations, initialised, false, opt.ipopt_max_cpu_s);
    X = nlp->solution;
  } else {
    // L0 = chol(P0), with a jitter of 1e-12 ||P0|| where Q is only semi-definite and P0 singular.
    Eigen::LLT<Mat> llt(*P0);
    if (llt.info() != Eigen::Success) llt.compute(*P0 + 1e-12 * P0->norm() * Mat::Identity(n, n));
    if (llt.info() != Eigen::Success) {
      r.status = RiccatiStatus::kInvalidInput;
      r.message = "ipopt-gain: the value P0 of K0 is not positive semi-definite (is Q - S R^-1 S^T >= 0?)";
      return done();
    }
    X = solve_gain_form(p, *K0, llt, opt, r, st, initialised);
  }
  if (!initialised) {
    r.status = RiccatiStatus::kNumericalFailure;
    r.message = "Ipopt could not be initialised";
    return done();
  }
  if (X.size() == 0) {
    r.status = RiccatiStatus::kNumericalFailure;
    r.message = fmt::format("Ipopt returned status {} without a solution", static_cast<int>(st));
    return done();
  }
  // Certify exactly as the direct methods do (with the stricter residual bound of an unrefined solution).
  // Gain form: X = L L^T of the optimal gain, checked against the ARE (not only the Lyapunov constraint),
  // and K recomputed from X as for every method.
  const int iterations = r.iterations;
  certify_solution(p, X, r, std::min(opt.residual_tol, 1e-12));
  r.method = method;
  r.iterations = iterations;
  estimate_forward_error(p, r);
  judge_ipopt_solution(st, opt, r);
  return done();
}

}  // namespace flexarm
