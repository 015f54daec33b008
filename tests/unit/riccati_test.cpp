// Riccati solvers against the CAREX/DAREX collection (../shared/data/riccati) and the reference
// solvers' measured accuracy (its README's table), known answers, Newton iterates and bad inputs.
#include "flexarm/riccati/riccati.hpp"

#include <gtest/gtest.h>
#include <fmt/format.h>

#include "test_support.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/QR>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <chrono>
#include <random>
#include <regex>

#include "flexarm/riccati_job/riccati_input.hpp"

namespace flexarm {
namespace {

namespace fs = std::filesystem;

using testing::shared_data;

struct Reference {
  double relres{INFINITY}, relerr{INFINITY};  // best of scipy, SB02MD, SB02OD
};

// The README's table: | file | n | m | scipy | SB02MD | SB02OD | Octave |, cells "relres / relerr" or FAIL.
std::map<std::string, Reference> reference_table(const fs::path& readme) {
  std::map<std::string, Reference> out;
  std::ifstream in(readme);
  std::string line;
  const std::regex num(R"(([0-9.]+e[+-][0-9]+))");
  while (std::getline(in, line)) {
    if (line.rfind("| carex", 0) != 0 && line.rfind("| darex", 0) != 0) continue;
    std::vector<std::string> cells;
    std::stringstream ss(line.substr(1));
    for (std::string c; std::getline(ss, c, '|');) cells.push_back(c);
    if (cells.size() < 6) continue;
    std::string name = cells[0];
    name.erase(std::remove(name.begin(), name.end(), ' '), name.end());
    Reference r;
    for (int k = 3; k <= 5; ++k) {
      std::vector<double> v;
      for (std::sregex_iterator it(cells[static_cast<size_t>(k)].begin(), cells[static_cast<size_t>(k)].end(), num), e;
           it != e; ++it)
        v.push_back(std::stod((*it)[1]));
      if (!v.empty()) r.relres = std::min(r.relres, v[0]);
      if (v.size() > 1) r.relerr = std::min(r.relerr, v[1]);
    }
    out[name] = r;
  }
  return out;
}

TEST(Riccati, CollectionAccuracyAgainstTheReferenceSolvers) {
  const fs::path root = shared_data() / "riccati";
  FLEXARM_REQUIRE_DATA(root / "README.md");
  const auto ref = reference_table(root / "README.md");
  ASSERT_GE(ref.size(), 40u);
  int checked = 0;
  for (const char* dir : {"carex", "darex"})
    for (const auto& e : fs::directory_iterator(root / dir)) {
      const std::string name = e.path().stem().string();
      SCOPED_TRACE(name);
      const auto in = load_riccati_input(e.path().string());
      const auto r = solve_riccati(in.problem);
      const auto it = ref.find(name);
      ASSERT_NE(it, ref.end());
      const double relerr = in.X_known ? (r.X - *in.X_known).norm() / in.X_known->norm() : NAN;
      std::printf("%-30s %-24s %-10s relres %.2e (best ref %.2e)  relerr %.2e (best ref %.2e)\n", name.c_str(),
                  to_string(r.status), method_label(r).c_str(), r.residual_rel, it->second.relres, relerr,
                  it->second.relerr);
      if (name == "carex_2_5_eps0_default") {
        // No stabilising solution (closed loop exactly +-i). Its computed closed loop is as near the axis
        // as CAREX 2.8's, whose stabilising solution is 1e-12 off it; 2.8 is an LQR problem (Q >= 0,
        // stabilisable, observable) whose stabilising solution exists by theory, 2.5 has an indefinite Q.
        EXPECT_FALSE(r.ok());
        EXPECT_EQ(r.status, RiccatiStatus::kBoundaryEigenvalues) << r.message;
        EXPECT_NE(r.message.find("indefinite"), std::string::npos) << r.message;
        continue;
      }
      EXPECT_TRUE(r.ok()) << r.message;
      EXPECT_TRUE(r.stabilizing);
      EXPECT_LE(r.residual_rel, 10 * it->second.relres);
      if (in.X_known && std::isfinite(it->second.relerr)) {
        EXPECT_LE(relerr, 10 * it->second.relerr);
      }
      ++checked;
    }
  EXPECT_GE(checked, 49);
}

}  // namespace
}  // namespace flexarm

#include "flexarm/riccati/matrix_equations.hpp"
#include "flexarm/learning/policy_iteration.hpp"

namespace flexarm {
namespace {

RiccatiProblem double_integrator_care() {
  RiccatiProblem p;
  p.A = Mat::Zero(4, 4);
  p.A.topRightCorner(2, 2).setIdentity();
  p.B = Mat::Zero(4, 2);
  p.B.bottomRows(2).setIdentity();
  p.Q = Mat::Identity(4, 4);
  p.R = Mat::Identity(2, 2);
  return p;
}

Mat random_matrix(std::mt19937& g, int r, int c) {
  std::normal_distribution<double> d;
  Mat M(r, c);
  for (int i = 0; i < r * c; ++i) M.data()[i] = d(g);
  return M;
}

TEST(Riccati, DoubleIntegratorPerJointGivesKpOneKdSqrt3) {
  for (auto m : {RiccatiMethod::kAuto, RiccatiMethod::kSchur, RiccatiMethod::kQz, RiccatiMethod::kNewton}) {
    RiccatiOptions o;
    o.method = m;
    const auto r = solve_riccati(double_integrator_care(), o);
    ASSERT_TRUE(r.ok()) << to_string(m) << ": " << r.message;
    EXPECT_NEAR(r.K(0, 0), 1.0, 1e-13);
    EXPECT_NEAR(r.K(0, 2), std::sqrt(3.0), 1e-13);
    EXPECT_NEAR(r.K(1, 1), 1.0, 1e-13);
    EXPECT_NEAR(r.K(1, 3), std::sqrt(3.0), 1e-13);
    EXPECT_NEAR(r.K(0, 1), 0.0, 1e-13);
  }
}

TEST(Riccati, RandomProblemsAgreeAcrossMethods) {
  std::mt19937 g(3);
  for (int trial = 0; trial < 20; ++trial) {
    const int n = 2 + trial % 7, m = 1 + trial % 3;
    RiccatiProblem p;
    p.domain = trial % 2 ? TimeDomain::kDiscrete : TimeDomain::kContinuous;
    p.A = random_matrix(g, n, n) * (p.domain == TimeDomain::kDiscrete ? 0.6 : 1.0);
    p.B = random_matrix(g, n, m);
    const Mat C = random_matrix(g, n, n);
    p.Q = C.transpose() * C + 0.1 * Mat::Identity(n, n);
    const Mat D = random_matrix(g, m, m);
    p.R = D.transpose() * D + 0.5 * Mat::Identity(m, m);
    if (trial % 4 == 3) p.S = 0.1 * random_matrix(g, n, m);
    RiccatiOptions o;
    o.method = RiccatiMethod::kQz;
    const auto a = solve_riccati(p, o);
    ASSERT_TRUE(a.ok()) << trial << ": " << a.message;
    for (auto m2 : {RiccatiMethod::kSchur, RiccatiMethod::kAuto}) {
      o.method = m2;
      const auto b = solve_riccati(p, o);
      ASSERT_TRUE(b.ok()) << trial << " " << to_string(m2) << ": " << b.message;
      FLEXARM_EXPECT_MATRIX_NEAR(a.X, b.X, 1e-9 * a.X.norm()) << trial;
    }
    EXPECT_LE(a.residual_rel, 1e-12) << trial;
  }
}

// The stabilisability test (ordered Schur + controllability staircase, O(n^3)) on a plant with one
// hidden unreachable unstable mode, in both time domains: A = V diag(A0, lambda) V^T, B = V [B0; 0] with
// a random orthogonal V, so no entry of A or B shows the mode. Not stabilisable, the mode named; the
// same plant with the last row of B non-zero is stabilisable and solved.
TEST(Riccati, AHiddenUnreachableUnstableModeIsFoundAndNamed) {
  std::mt19937 g(11);
  const int n = 80, m = 3;
  for (const bool discrete : {false, true}) {
    const double lambda = discrete ? 1.7 : 0.7;
    Mat A = Mat::Zero(n, n);
    A.topLeftCorner(n - 1, n - 1) = random_matrix(g, n - 1, n - 1) * (discrete ? 0.1 : 1.0);
    A(n - 1, n - 1) = lambda;
    Mat B = random_matrix(g, n, m);
    B.row(n - 1).setZero();
    const Eigen::HouseholderQR<Mat> qr(random_matrix(g, n, n));
    const Mat V = qr.householderQ();
    RiccatiProblem p;
    p.domain = discrete ? TimeDomain::kDiscrete : TimeDomain::kContinuous;
    p.A = V * A * V.transpose();
    p.B = V * B;
    p.Q = Mat::Identity(n, n);
    p.R = Mat::Identity(m, m);
    const auto r = solve_riccati(p);
    EXPECT_EQ(r.status, RiccatiStatus::kNotStabilizable) << r.message;
    EXPECT_NE(r.message.find(fmt::format("lambda = {:.6g}", lambda)), std::string::npos) << r.message;
    EXPECT_NE(r.message.find("1 of the"), std::string::npos) << r.message;
    B.row(n - 1).setConstant(0.3);
    p.B = V * B;
    const auto s2 = solve_riccati(p);
    EXPECT_TRUE(s2.ok()) << s2.message;
  }
}

// A random CARE of n = 400 (A, B Gaussian, m = 10, Q = R = I): a stabilising solution exists (R > 0, Q > 0,
// (A, B) controllable), but its stable subspace basis is too ill-conditioned (cond U11 ~ 1e17) for the
// Schur and QZ methods in double precision, as for scipy's solve_continuous_are ("Failed to find a
// finite solution"). The status must say that (numerical_failure, naming the guarantee), never "no
// stabilising solution"; and the stabilisability test must take O(n^3) (it took 1293 s with one complex
// SVD per mode; here it is one Schur form and a staircase).
TEST(Riccati, ALargeCareTheMethodsCannotSolveIsANumericalFailureNotANonExistence) {
  std::mt19937 g(1);
  const int n = 400, m = 10;
  RiccatiProblem p;
  p.A = random_matrix(g, n, n);
  p.B = random_matrix(g, n, m);
  p.Q = Mat::Identity(n, n);
  p.R = Mat::Identity(m, m);
  const auto r = solve_riccati(p);
  std::printf("n = 400: %s, residual %.3g, cond U11 %.3g, %.1f s\n", to_string(r.status), r.residual_rel, r.condition,
              r.time_s);
  EXPECT_NE(r.status, RiccatiStatus::kNoStabilizingSolution) << r.message;
  EXPECT_NE(r.status, RiccatiStatus::kNotStabilizable) << r.message;
  if (r.status == RiccatiStatus::kNumericalFailure) {
    EXPECT_NE(r.message.find("a stabilising solution exists"), std::string::npos) << r.message;
  }
}

// LAPACK's argument errors go to flexarm's XERBLA (src/solvers/lapack.cpp), never to stdout, where
// OpenBLAS's own handler printed "** On entry to DGEEV parameter number 3 ..." into --json output.
extern "C" void dgeev_(const char*, const char*, const int*, double*, const int*, double*, double*, double*,
                       const int*, double*, const int*, double*, const int*, int*, size_t, size_t);
TEST(Riccati, LapackArgumentErrorsAreNotPrintedOnStdout) {
  const char no = 'N';
  const int n = -1, one = 1, lwork = 1;
  double a = 0, wr = 0, wi = 0, v = 0, work = 0;
  int info = 0;
  ::testing::internal::CaptureStdout();
  dgeev_(&no, &no, &n, &a, &one, &wr, &wi, &v, &one, &v, &one, &work, &lwork, &info, 1, 1);
  const std::string out = ::testing::internal::GetCapturedStdout();
  EXPECT_EQ(info, -3);  // N < 0: the routine refused, through XERBLA
  EXPECT_EQ(out, "");
}

// Discrete time with an unstable A and no K0 given: the discount-continuation gain must stabilise, and
// Newton (Hewer) from it must reach the Schur solution; a K0-free ipopt-p likewise.
TEST(Riccati, DiscreteUnstablePlantsGetAStabilisingK0ByDiscountContinuation) {
  std::mt19937 g(11);
  int unstable = 0;
  for (int trial = 0; trial < 12; ++trial) {
    const int n = 2 + trial % 5, m = 1 + trial % 2;
    RiccatiProblem p;
    p.domain = TimeDomain::kDiscrete;
    p.A = random_matrix(g, n, n) * (1.0 + 0.3 * (trial % 3));
    p.B = random_matrix(g, n, m);
    p.Q = Mat::Identity(n, n);
    p.R = Mat::Identity(m, m);
    const double rho = Eigen::EigenSolver<Mat>(p.A).eigenvalues().cwiseAbs().maxCoeff();
    if (rho < 1.05) continue;
    ++unstable;
    std::string why;
    const auto K0 = stabilizing_gain(normalized(p), why);
    ASSERT_TRUE(K0) << trial << ": " << why;
    const double rho_c = Eigen::EigenSolver<Mat>(p.A - p.B * *K0).eigenvalues().cwiseAbs().maxCoeff();
    EXPECT_LT(rho_c, 1.0) << trial;
    const auto direct = solve_riccati(p);
    ASSERT_TRUE(direct.ok()) << direct.message;
    RiccatiOptions o;
    o.method = RiccatiMethod::kNewton;
    const auto nt = solve_riccati(p, o);
    ASSERT_TRUE(nt.ok()) << trial << ": " << nt.message;
    FLEXARM_EXPECT_MATRIX_NEAR(nt.X, direct.X, 1e-9 * direct.X.norm()) << trial;
  }
  EXPECT_GE(unstable, 6);
  // An unreachable unstable mode: no stabilising gain, and the reason says so.
  RiccatiProblem p;
  p.domain = TimeDomain::kDiscrete;
  p.A = (Mat(2, 2) << 1.5, 0, 0, 0.5).finished();
  p.B = (Mat(2, 1) << 0, 1).finished();
  p.Q = Mat::Identity(2, 2);
  p.R = Mat::Identity(1, 1);
  std::string why;
  EXPECT_FALSE(stabilizing_gain(normalized(p), why));
  EXPECT_NE(why.find("stabilisable"), std::string::npos) << why;
}

TEST(Riccati, KleinmanIteratesFromAGivenGainAreReproducedIterateByIterate) {
  // Newton's X_k against an independent evaluation: the Kronecker-form Lyapunov equation of K_{k-1}.
  const RiccatiProblem p = double_integrator_care();
  Mat K0 = Mat::Zero(2, 4);
  K0(0, 0) = K0(1, 1) = 4.5;
  K0(0, 2) = K0(1, 3) = 5.5;
  const auto it = newton_iterates(p, K0, 8);
  ASSERT_GE(it.size(), 6u);
  Mat K = K0;
  for (size_t k = 0; k < it.size(); ++k) {
    const Mat Ac = p.A - p.B * K;
    const Mat C = p.Q + K.transpose() * p.R * K;
    // A_c^T X + X A_c + C = 0  <=>  (I (x) A_c^T + A_c^T (x) I) vec X = -vec C
    const int n = 4;
    Mat L = Mat::Zero(n * n, n * n);
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) {
        L.block(i * n, j * n, n, n) += Ac(j, i) * Mat::Identity(n, n);
        if (i == j) L.block(i * n, j * n, n, n) += Ac.transpose();
      }
    const Vec x = L.fullPivLu().solve(-Eigen::Map<const Vec>(C.data(), n * n));
    const Mat X = Eigen::Map<const Mat>(x.data(), n, n);
    FLEXARM_EXPECT_MATRIX_NEAR(it[k].X, X, 1e-12 * X.norm()) << k;
    K = p.R.ldlt().solve(p.B.transpose() * X);
    FLEXARM_EXPECT_MATRIX_NEAR(it[k].K, K, 1e-12 * K.norm()) << k;
  }
}

TEST(Riccati, HewerIteratesAndTheDiscountedDareMatchThePolicyIterationOfTheLearningArea) {
  // Two independent implementations: riccati's Newton (Stein by doubling) and learning's Hewer
  // (Stein by Kronecker), on the sampled, discounted double integrator.
  const double T = 0.01, gamma = 0.98;
  RiccatiProblem p;
  p.domain = TimeDomain::kDiscrete;
  sampled_double_integrator(T, p.A, p.B);
  p.Q = T * Mat::Identity(4, 4);
  p.R = T * Mat::Identity(2, 2);
  p.discount = gamma;
  Mat K0 = Mat::Zero(2, 4);
  K0(0, 0) = K0(1, 1) = 4.5;
  K0(0, 2) = K0(1, 3) = 5.5;
  const auto mine = newton_iterates(p, K0, 5);
  const auto ref = hewer_iterates(p.A, p.B, p.Q, p.R, K0, gamma, 5);
  ASSERT_EQ(mine.size(), ref.size());
  for (size_t k = 0; k < ref.size(); ++k) {
    FLEXARM_EXPECT_MATRIX_NEAR(mine[k].X, ref[k].P, 1e-9 * ref[k].P.norm()) << k;
    FLEXARM_EXPECT_MATRIX_NEAR(mine[k].K, ref[k].K, 1e-9 * ref[k].K.norm()) << k;
  }
  const auto r = solve_riccati(p);
  ASSERT_TRUE(r.ok()) << r.message;
  const auto conv = hewer_iterates(p.A, p.B, p.Q, p.R, K0, gamma, 60);
  FLEXARM_EXPECT_MATRIX_NEAR(r.K, conv.back().K, 1e-9 * r.K.norm());
}

TEST(Riccati, ContinuousDiscountShiftsA) {
  RiccatiProblem p = double_integrator_care();
  p.discount_rate = 0.4;
  RiccatiProblem q = double_integrator_care();
  q.A -= 0.2 * Mat::Identity(4, 4);
  const auto a = solve_riccati(p), b = solve_riccati(q);
  ASSERT_TRUE(a.ok() && b.ok());
  FLEXARM_EXPECT_MATRIX_NEAR(a.X, b.X, 1e-13 * b.X.norm());
}

// CAREX 2.5 (Laub's H-infinity example) at margins the collection does not have: A = [3-e 1; 4 2-e],
// B = [1; 1], R = 1, Q = [4e-11 2e-5; 2e-5 2e-2] (indefinite), solved by X = [2 1; 1 1] for every e (the
// residual vanishes exactly: a known answer), with closed loop A - B B^T X = [-e -1; 1 -e], eigenvalues
// -e +- i. For e > 0 X is the stabilising solution and must be reported, however small e; for e = 0
// the closed loop is on the axis and no stabilising solution exists: the status must say so.
/// CAREX 2.5 (Laub's H-infinity example) at margin e: closed loop -e +- i, X = [2 1; 1 1] for every e.
RiccatiProblem laub_hinf(double e) {
  RiccatiProblem p;
  p.A = (Mat(2, 2) << 3 - e, 1, 4, 2 - e).finished();
  p.B = (Mat(2, 1) << 1, 1).finished();
  p.R = Mat::Identity(1, 1);
  p.Q = (Mat(2, 2) << 4 * e - 11, 2 * e - 5, 2 * e - 5, 2 * e - 2).finished();
  return p;
}

TEST(Riccati, LaubHInfinityFamilyIsCertifiedDownToTinyMarginsAndRefusedOnTheAxis) {
  for (const double e : {1e-2, 1e-4, 1e-6, 1e-7, 0.0}) {
    SCOPED_TRACE(e);
    const RiccatiProblem p = laub_hinf(e);
    const Mat X = (Mat(2, 2) << 2, 1, 1, 1).finished();
    ASSERT_LE(riccati_residual(p, X), 1e-15);
    const auto r = solve_riccati(p);
    if (e == 0.0) {
      EXPECT_EQ(r.status, RiccatiStatus::kBoundaryEigenvalues) << r.message;
      continue;
    }
    ASSERT_TRUE(r.ok()) << r.message;
    EXPECT_TRUE(r.stabilizing);
    // Forward error of an ARE whose closed loop is e from the axis: O(eps / e).
    EXPECT_LE((r.X - X).norm() / X.norm(), 1e-14 / e);
    for (const auto& l : r.closed_loop_eigenvalues) EXPECT_NEAR(l.real(), -e, 1e-14 / e * 10);
  }
}

// Issue #31's accuracy regression: near the axis (closed loop -e +- i) a residual at rounding level hides a
// forward error magnified by 1/e. With e a power of two the data are exact and so is X = [2 1; 1 1]; the
// refinement, driven by the forward-error estimate once the residual is at its floor, reaches scipy's and
// SLICOT's accuracy (2.2e-14 at e = 1e-3; the residual-driven loop stopped at 3.1e-13, no step taken).
TEST(Riccati, RefinementFollowsTheForwardErrorEstimateNearTheAxis) {
  for (const int k : {7, 10, 14}) {
    const double e = std::ldexp(1.0, -k);
    SCOPED_TRACE(e);
    const RiccatiProblem p = laub_hinf(e);
    const Mat X = (Mat(2, 2) << 2, 1, 1, 1).finished();
    const auto r = solve_riccati(p);
    ASSERT_TRUE(r.ok()) << r.message;
    const double relerr = (r.X - X).norm() / X.norm();
    std::printf("e = 2^-%d: relerr %.3g, forward-error estimate %.3g, refinement steps %d\n", k, relerr,
                r.forward_error, r.iterations);
    EXPECT_LE(relerr, 0.1 * std::numeric_limits<double>::epsilon() / e);
    EXPECT_LE(relerr, 10 * r.forward_error + 4 * std::numeric_limits<double>::epsilon());  // the estimate is honest
  }
}

// Issue #31: Hamiltonians whose every eigenvalue is on the imaginary axis (scalar 0 x' = u with Q = -1: H's
// eigenvalues +-i; and a 2-state oscillator with an indefinite Q) have no stabilising solution, and nothing
// may say one exists.
TEST(Riccati, AHamiltonianWithEveryEigenvalueOnTheAxisHasNoSolutionSaidToExist) {
  std::vector<RiccatiProblem> cases(2);
  cases[0].A = Mat::Zero(1, 1);
  cases[0].B = Mat::Identity(1, 1);
  cases[0].Q = -Mat::Identity(1, 1);
  cases[0].R = Mat::Identity(1, 1);
  cases[1].A = (Mat(2, 2) << 0, 1, -1, 0).finished();
  cases[1].B = (Mat(2, 1) << 0, 1).finished();
  cases[1].Q = (Mat(2, 2) << -1, 0, 0, -1).finished();
  cases[1].R = Mat::Identity(1, 1);
  for (const auto& p : cases) {
    SCOPED_TRACE(p.A.rows());
    RiccatiProblem h = p;
    const Mat G = p.B * p.R.inverse() * p.B.transpose();
    const auto n = p.A.rows();
    Mat H(2 * n, 2 * n);
    H << p.A, -G, -p.Q, -p.A.transpose();
    const Eigen::VectorXcd eig = Eigen::EigenSolver<Mat>(H).eigenvalues();
    for (const auto& l : eig) ASSERT_LT(std::abs(l.real()), 1e-8) << l;
    const auto r = solve_riccati(h);
    EXPECT_FALSE(r.ok()) << to_string(r.status);
    for (const auto& d : r.diagnostics) EXPECT_EQ(d.find("solution exists"), std::string::npos) << d;
    EXPECT_EQ(r.message.find("solution exists"), std::string::npos) << r.message;
  }
}

// A mode on the imaginary axis that Q does not see (A = diag(0, -1), Q = diag(0, 1)): stabilisable,
// but the Hamiltonian has eigenvalues on the axis and no stabilising solution exists; the status says
// so and the diagnostics name the unobservable mode.
TEST(Riccati, UnobservableModeOnTheAxisIsNamed) {
  RiccatiProblem p;
  p.A = (Mat(2, 2) << 0, 0, 0, -1).finished();
  p.B = (Mat(2, 1) << 1, 1).finished();
  p.Q = (Mat(2, 2) << 0, 0, 0, 1).finished();
  p.R = Mat::Identity(1, 1);
  const auto r = solve_riccati(p);
  EXPECT_FALSE(r.ok());
  std::string all;
  for (const auto& d : r.diagnostics) all += d + "\n";
  EXPECT_NE(all.find("is not observable through Q"), std::string::npos) << all << r.message;
}

TEST(Riccati, UnstabilisableAndBadInputsAreRejectedWithTheCause) {
  RiccatiProblem p = double_integrator_care();
  p.B(3, 1) = 0.0;  // joint 2 has no input: its double-integrator modes at 0 are unreachable
  auto r = solve_riccati(p);
  EXPECT_EQ(r.status, RiccatiStatus::kNotStabilizable);
  EXPECT_NE(r.message.find("not stabilisable"), std::string::npos) << r.message;
  p = double_integrator_care();
  p.R(1, 1) = -1.0;
  r = solve_riccati(p);
  EXPECT_EQ(r.status, RiccatiStatus::kRNotPositiveDefinite);
  p = double_integrator_care();
  p.Q = Mat::Identity(3, 3);
  r = solve_riccati(p);
  EXPECT_EQ(r.status, RiccatiStatus::kInvalidInput);
  EXPECT_NE(r.message.find("Q is 3x3, expected 4x4"), std::string::npos) << r.message;
  RiccatiOptions o;
  o.method = RiccatiMethod::kNewton;
  o.K0 = Mat::Zero(2, 4);  // does not stabilise the double integrator
  r = solve_riccati(double_integrator_care(), o);
  EXPECT_EQ(r.status, RiccatiStatus::kInvalidInput);
  EXPECT_NE(r.message.find("K0 does not stabilise"), std::string::npos);
}

TEST(Riccati, PaperDoubleIntegratorFileIfPresent) {
  const fs::path f = shared_data() / "rl" / "subudhi_double_integrator.json";
  FLEXARM_REQUIRE_DATA(f);
  const auto in = load_riccati_input(f.string());
  const auto r = solve_riccati(in.problem);
  ASSERT_TRUE(r.ok()) << r.message;
  EXPECT_NEAR(r.K(0, 0), 1.0, 1e-12);
  EXPECT_NEAR(r.K(0, 2), std::sqrt(3.0), 1e-12);
}

}  // namespace
}  // namespace flexarm

#include "flexarm/riccati/ipopt_lqr.hpp"

namespace flexarm {
namespace {

/// Calls f(name, Ipopt's solution in that form from the case's K0, direct solution) for every
/// CAREX/DAREX case with n <= 12 whose direct solution is ok (and, unless allow_near_boundary, not near
/// the boundary).
template <typename F>
void for_each_small_collection_case(const fs::path& root, bool allow_near_boundary, IpoptForm form, F f) {
  for (const char* dir : {"carex", "darex"})
    for (const auto& e : fs::directory_iterator(root / dir)) {
      const auto in = load_riccati_input(e.path().string());
      if (in.problem.A.rows() > 12) continue;
      const std::string name = e.path().stem().string();
      SCOPED_TRACE(name);
      const auto direct = solve_riccati(in.problem);
      if (!direct.ok() || (!allow_near_boundary && direct.near_boundary)) continue;
      RiccatiOptions o;
      o.K0 = in.K0;
      f(name, solve_lqr_ipopt(in.problem, o, form), direct);
    }
}

TEST(RiccatiIpopt, PFormAgreesWithTheDirectSolutionOnTheCollectionUpToN12) {
  const fs::path root = shared_data() / "riccati";
  FLEXARM_REQUIRE_DATA(root);
  int agreed = 0, refused = 0;
  for_each_small_collection_case(root, false, IpoptForm::kP,
                                 [&](const std::string& name, const auto& ip, const auto& direct) {
    if (ip.status == RiccatiStatus::kInvalidInput) {  // no stabilising K0 available: says why
      EXPECT_NE(ip.message.find("K0"), std::string::npos);
      ++refused;
      return;
    }
    // NaN when Ipopt returned no X (a failed run): the comparison below then counts it as not agreed.
    const double agree = ip.X.rows() == direct.X.rows() && ip.X.cols() == direct.X.cols()
                             ? (ip.X - direct.X).norm() / direct.X.norm()
                             : NAN;
    if (ip.ok()) {
      EXPECT_EQ(ip.X.rows(), direct.X.rows()) << name << ": ok without a solution";
    }
    std::printf("%-28s ipopt %-22s iterations %3d agreement %.2e residual %.2e\n", name.c_str(), to_string(ip.status),
                ip.iterations, agree, ip.residual_rel);
    if (ip.ok() && agree <= 1e-9) {
      ++agreed;
    } else {
      // the only acceptable other outcome is a status that says why (never a wrong "ok")
      EXPECT_FALSE(ip.ok() && !(agree <= 1e-9)) << "ok but disagrees by " << agree;
    }
  });
  std::printf("ipopt-p agreed on %d problems, refused %d (no stabilising K0)\n", agreed, refused);
  EXPECT_GE(agreed, 15);
}

// The gain form (min tr P over K and L, P = L L^T, s.t. the closed-loop Lyapunov / Stein equation):
// the same contract as the P-form — agreement with the direct solution to 1e-9 or a status saying why.
TEST(RiccatiIpopt, GainFormAgreesWithTheDirectSolutionOrSaysWhy) {
  const fs::path root = shared_data() / "riccati";
  FLEXARM_REQUIRE_DATA(root);
  int agreed = 0, other = 0;
  for_each_small_collection_case(root, true, IpoptForm::kGain,
                                 [&](const std::string& name, const auto& ip, const auto& direct) {
    const double agree = ip.X.size() ? (ip.X - direct.X).norm() / direct.X.norm() : NAN;
    std::printf("%-28s ipopt-gain %-22s iterations %3d agreement %.2e\n", name.c_str(), to_string(ip.status),
                ip.iterations, agree);
    if (ip.ok()) {
      EXPECT_LE(agree, 1e-9);  // never a wrong "ok"
      ++agreed;
    } else {
      EXPECT_FALSE(ip.message.empty());
      ++other;
    }
  });
  std::printf("ipopt-gain agreed on %d problems, said why on %d\n", agreed, other);
  EXPECT_GE(agreed, 15);
}

// Known answer K = [1, sqrt 3] per joint, from Bass's K0 (the exact-Hessian run ends in local
// infeasibility there; the limited-memory rerun finds it). The double integrator sampled at 10 ms with
// Q T, R T is not in this test: measured, both runs end in local infeasibility (docs/RICCATI.md).
TEST(RiccatiIpopt, GainFormFindsTheDoubleIntegratorGain) {
  const RiccatiProblem p = double_integrator_care();
  const auto r = solve_lqr_ipopt(p, {}, IpoptForm::kGain);
  ASSERT_TRUE(r.ok()) << r.message;
  EXPECT_NEAR(r.K(0, 0), 1.0, 1e-9);
  EXPECT_NEAR(r.K(1, 1), 1.0, 1e-9);
  EXPECT_NEAR(r.K(0, 2), std::sqrt(3.0), 1e-9);
  EXPECT_NEAR(r.K(1, 3), std::sqrt(3.0), 1e-9);
  EXPECT_NEAR(r.K(0, 1), 0.0, 1e-9);
}

TEST(RiccatiIpopt, DoubleIntegratorInBothTimeDomains) {
  RiccatiProblem p = double_integrator_care();
  auto r = solve_lqr_ipopt(p);
  ASSERT_TRUE(r.ok()) << r.message;
  EXPECT_NEAR(r.K(0, 2), std::sqrt(3.0), 1e-9);
  // sampled at 10 ms with Qd = Q T, Rd = R T, from Table II's stabilising 4.5 / 5.5
  const double T = 0.01;
  p.domain = TimeDomain::kDiscrete;
  sampled_double_integrator(T, p.A, p.B);
  p.Q *= T;
  p.R *= T;
  RiccatiOptions o;
  o.K0 = Mat::Zero(2, 4);
  o.K0(0, 0) = o.K0(1, 1) = 4.5;
  o.K0(0, 2) = o.K0(1, 3) = 5.5;
  r = solve_lqr_ipopt(p, o);
  ASSERT_TRUE(r.ok()) << r.message;
  const auto d = solve_riccati(p);
  FLEXARM_EXPECT_MATRIX_NEAR(r.X, d.X, 1e-9 * d.X.norm());
}

}  // namespace
}  // namespace flexarm

namespace flexarm {
namespace {

// Issue #31: an Ipopt method has a time bound (an n = 30 gain form ran for minutes). With a tiny bound it
// ends not_converged, saying the bound was reached; never a hang.
TEST(RiccatiIpopt, ARunStopsAtItsCpuTimeBoundAndSaysSo) {
  std::mt19937 g(31);
  std::normal_distribution<double> d;
  const int n = 30, m = 3;
  RiccatiProblem p;
  p.A = Mat(n, n);
  p.B = Mat(n, m);
  for (int i = 0; i < n * n; ++i) p.A.data()[i] = d(g);
  for (int i = 0; i < n * m; ++i) p.B.data()[i] = d(g);
  p.Q = Mat::Identity(n, n);
  p.R = Mat::Identity(m, m);
  RiccatiOptions o;
  o.method = RiccatiMethod::kIpoptGain;
  o.ipopt_max_cpu_s = 0.05;
  const auto t0 = std::chrono::steady_clock::now();
  const auto r = solve_riccati(p, o);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_EQ(r.status, RiccatiStatus::kNotConverged) << r.message;
  EXPECT_NE(r.message.find("CPU-time bound"), std::string::npos) << r.message;
  EXPECT_LT(s, 10.0);
}

}  // namespace
}  // namespace flexarm
