// Policy iteration: the data-based critic with exact data reproduces model-based policy iteration
// (Hewer) iterate by iterate; the basis maps; the Stein solver; the continuous-time limit.
#include "flexarm/learning/policy_iteration.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "flexarm/riccati/matrix_equations.hpp"
#include "flexarm/learning/q_critic.hpp"
#include "flexarm/learning/quadratic_critic.hpp"

#include "test_support.hpp"

namespace flexarm {
namespace {

void double_integrator(double T, Mat& A, Mat& B) { sampled_double_integrator(T, A, B); }

Mat table2_gain() {
  Mat K = Mat::Zero(2, 4);
  K(0, 0) = K(1, 1) = 4.5;
  K(0, 2) = K(1, 3) = 5.5;
  return K;
}

TEST(QuadraticCritic, WeightsAndMatrixAreInverseMapsAndMatchTheQuadraticForm) {
  std::mt19937 g(1);
  std::normal_distribution<double> d;
  Mat M(4, 4);
  for (int i = 0; i < 16; ++i) M.data()[i] = d(g);
  const Mat P = M * M.transpose();
  const Vec W = matrix_to_weights(P);
  FLEXARM_EXPECT_MATRIX_NEAR(weights_to_matrix(W, 4), P, 1e-15 * P.norm());
  Vec x(4), psi(10);
  for (int i = 0; i < 4; ++i) x(i) = d(g);
  quadratic_basis(x, psi);
  EXPECT_NEAR(W.dot(psi), x.dot(P * x), 1e-13 * x.dot(P * x));
}

TEST(Stein, SolvesTheDiscreteLyapunovEquation) {
  Mat A, B;
  double_integrator(0.01, A, B);
  const Mat Ac = A - B * table2_gain();
  const Mat Q = Mat::Identity(4, 4);
  const auto P = solve_stein(Ac, Q, 0.99);
  ASSERT_TRUE(P.has_value());
  FLEXARM_EXPECT_MATRIX_NEAR(*P - Q, 0.99 * Ac.transpose() * *P * Ac, 1e-10 * P->norm());
}

TEST(PolicyIteration, HewerConvergesToTheContinuousLqrGainAsTheSamplePeriodShrinks) {
  // Q = R = I on the double integrator: the continuous-time LQR gain is Kp = 1, Kd = sqrt(3) per joint
  // (not Table II's 4.5 / 5.5); the sampled problem with Qd = Q T, Rd = R T tends to it as T -> 0.
  for (double T : {1e-2, 1e-3}) {
    Mat A, B;
    double_integrator(T, A, B);
    const auto it = hewer_iterates(A, B, T * Mat::Identity(4, 4), T * Mat::Identity(2, 2), table2_gain(), 1.0, 30);
    ASSERT_EQ(it.size(), 30u);
    const Mat& K = it.back().K;
    EXPECT_NEAR(K(0, 0), 1.0, 2 * T);
    EXPECT_NEAR(K(0, 2), std::sqrt(3.0), 2 * T);
    EXPECT_NEAR(K(1, 1), 1.0, 2 * T);
    EXPECT_NEAR(K(0, 1), 0.0, 1e-12);
    // converged: the last two iterates agree to round-off
    FLEXARM_EXPECT_MATRIX_NEAR(it[29].K, it[28].K, 1e-12);
  }
}

TEST(PolicyIteration, LeastSquaresCriticWithExactDataReproducesHewerIterateByIterate) {
  const double T = 0.01, gamma = std::exp(-0.5 * T);
  Mat A, B;
  double_integrator(T, A, B);
  const Mat Qd = T * Mat::Identity(4, 4), Rd = T * Mat::Identity(2, 2);
  const auto hewer = hewer_iterates(A, B, Qd, Rd, table2_gain(), gamma, 6);
  ASSERT_EQ(hewer.size(), 6u);
  std::mt19937_64 rng(7);
  std::normal_distribution<double> noise;
  Vec x = Vec::Constant(4, 0.1);
  Mat K = table2_gain();
  for (int l = 0; l < 6; ++l) {
    std::vector<Vec> xs, xns;
    std::vector<double> rs;
    for (int k = 0; k < 40; ++k) {
      const Vec n = 0.5 * Vec::NullaryExpr(2, [&] { return noise(rng); });
      const Vec u = -K * x + n;
      const Vec x1 = A * x + B * u;
      const Vec upol = -K * x;
      xs.push_back(x);
      xns.push_back(x1 - B * (u - upol));  // what the policy alone would have done
      rs.push_back(x.dot(Qd * x) + upol.dot(Rd * upol));
      x = x1;
    }
    const auto fit = fit_critic_least_squares(xs, xns, rs, gamma);
    ASSERT_TRUE(fit.ok) << fit.reason;
    FLEXARM_EXPECT_MATRIX_NEAR(fit.P, hewer[static_cast<size_t>(l)].P, 1e-8 * hewer[static_cast<size_t>(l)].P.norm()) << l;
    K = improve_policy(A, B, Rd, fit.P, gamma);
    FLEXARM_EXPECT_MATRIX_NEAR(K, hewer[static_cast<size_t>(l)].K, 1e-8 * K.norm()) << l;
  }
}

TEST(PolicyIteration, RankDeficientRegressionIsRefused) {
  // Data along one direction only cannot determine ten weights.
  std::vector<Vec> xs, xns;
  std::vector<double> rs;
  for (int k = 0; k < 50; ++k) {
    xs.push_back(Vec::Constant(4, 0.1 * (k + 1)));
    xns.push_back(Vec::Constant(4, 0.09 * (k + 1)));
    rs.push_back(1.0);
  }
  const auto fit = fit_critic_least_squares(xs, xns, rs, 1.0);
  EXPECT_FALSE(fit.ok);
  EXPECT_LT(fit.rank, 10);
  EXPECT_NE(fit.reason.find("rank"), std::string::npos);
}

TEST(PolicyIteration, NonStabilisingPolicyHasNoValue) {
  Mat A, B;
  double_integrator(0.01, A, B);
  Mat K = table2_gain();
  K *= -1.0;
  EXPECT_FALSE(evaluate_policy(A, B, Mat::Identity(4, 4), Mat::Identity(2, 2), K, 1.0).has_value());
}

}  // namespace
}  // namespace flexarm

namespace flexarm {
namespace {

/// Transitions of x+ = A x + B u + c under u = -Kb x + n (n white), from x0.
struct Batch {
  Mat X, U, Xn;
};
Batch record(const Mat& A, const Mat& B, const Vec& c, const Mat& Kb, int N, double probe, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise;
  const auto n = A.rows(), m = B.cols();
  Batch b{Mat(n, N), Mat(m, N), Mat(n, N)};
  Vec x = Vec::Constant(n, 0.1);
  for (int k = 0; k < N; ++k) {
    const Vec u = -Kb * x + probe * Vec::NullaryExpr(m, [&] { return noise(rng); });
    b.X.col(k) = x;
    b.U.col(k) = u;
    x = A * x + B * u + c;
    b.Xn.col(k) = x;
  }
  return b;
}

double rel(const Mat& a, const Mat& b) { return (a - b).norm() / b.norm(); }

/// Table II's gain on the double integrator at T = 0.01 with Qd = Rd = T I, and Hewer's first step from it
/// (P_1 the value of K0, K_1 its improvement: the independent method the critic is checked against).
struct DoubleIntegratorCase {
  double T{0.01};
  Mat A, B, Qd, Rd;
  PolicyIterate hewer;
  explicit DoubleIntegratorCase(double gamma = 1.0) {
    double_integrator(T, A, B);
    Qd = T * Mat::Identity(4, 4);
    Rd = T * Mat::Identity(2, 2);
    hewer = hewer_iterates(A, B, Qd, Rd, table2_gain(), gamma, 1).at(0);
  }
};

TEST(QCritic, ExactLinearDataGiveHewersValueAndGreedyGainForEveryHorizon) {
  const DoubleIntegratorCase d;
  // Off-policy: the data come from another gain than the one evaluated.
  const Batch b = record(d.A, d.B, Vec::Zero(4), 0.5 * table2_gain(), 400, 0.5, 3);
  for (int horizon : {1, 20}) {
    for (bool affine : {false, true}) {
      QCriticOptions o;
      o.horizon = horizon;
      o.affine = affine;
      const QCritic c = evaluate_q_function(b.X, b.U, b.Xn, d.Qd, d.Rd, table2_gain(), o);
      ASSERT_TRUE(c.ok) << c.reason;
      EXPECT_EQ(c.unknowns, affine ? 21 + 7 : 21);
      EXPECT_LT(rel(c.P, d.hewer.P), 1e-8) << horizon << affine;
      EXPECT_LT(rel(c.K_greedy, d.hewer.K), 1e-8) << horizon << affine;
      if (affine) {
        EXPECT_LT(c.h.norm(), 1e-8 * c.H.norm());  // no offset in the data: no linear term
      }
    }
  }
}

TEST(QCritic, AnAffinePlantBiasesTheQuadraticCriticAndNotTheAffineOne) {
  const DoubleIntegratorCase d;
  // A constant acceleration bias (gravity, a feedforward error): x+ = A x + B u + c.
  const Vec c = d.B * Vec::Constant(2, 0.3);
  const Batch b = record(d.A, d.B, c, table2_gain(), 600, 0.5, 5);
  QCriticOptions o;
  o.affine = false;
  const QCritic quadratic = evaluate_q_function(b.X, b.U, b.Xn, d.Qd, d.Rd, table2_gain(), o);
  o.affine = true;
  const QCritic affine = evaluate_q_function(b.X, b.U, b.Xn, d.Qd, d.Rd, table2_gain(), o);
  ASSERT_TRUE(affine.ok) << affine.reason;
  EXPECT_LT(rel(affine.K_greedy, d.hewer.K), 1e-8);
  EXPECT_LT(rel(affine.P, d.hewer.P), 1e-8);
  // Under u = -K x + n the bias shifts the average cost: rho = E[x^T (Qd + K^T Rd K) x] - ... > 0.
  EXPECT_GT(affine.offset, 0.0);
  EXPECT_TRUE(!quadratic.ok || rel(quadratic.K_greedy, d.hewer.K) > 1e-4) << rel(quadratic.K_greedy, d.hewer.K);
}

TEST(QCritic, DiscountedMultiStepEquationsAreExactToo) {
  const double gamma = std::exp(-0.5 * 0.01);
  const DoubleIntegratorCase d(gamma);
  const Batch b = record(d.A, d.B, Vec::Zero(4), table2_gain(), 400, 0.5, 11);
  QCriticOptions o;
  o.gamma = gamma;
  o.horizon = 10;
  const QCritic c = evaluate_q_function(b.X, b.U, b.Xn, d.Qd, d.Rd, table2_gain(), o);
  ASSERT_TRUE(c.ok) << c.reason;
  EXPECT_LT(rel(c.K_greedy, d.hewer.K), 1e-8);
}

TEST(QCritic, TheActorsStepIsGaussNewtonTowardTheGreedyGain) {
  const DoubleIntegratorCase d;
  const Mat &A = d.A, &B = d.B, &Qd = d.Qd, &Rd = d.Rd;
  const Batch b = record(A, B, Vec::Zero(4), table2_gain(), 200, 0.5, 13);
  const QCritic c = evaluate_q_function(b.X, b.U, b.Xn, Qd, Rd, table2_gain(), QCriticOptions{});
  ASSERT_TRUE(c.ok) << c.reason;
  FLEXARM_EXPECT_MATRIX_NEAR(actor_step(table2_gain(), c, 1.0), c.K_greedy, 1e-14 * c.K_greedy.norm());
  FLEXARM_EXPECT_MATRIX_NEAR(actor_step(table2_gain(), c, 0.5), 0.5 * (table2_gain() + c.K_greedy), 1e-14 * c.K_greedy.norm());
  // Repeated steps of 1 are policy iteration: converge to the DARE's gain.
  const auto hewer = hewer_iterates(A, B, Qd, Rd, table2_gain(), 1.0, 12);
  Mat K = table2_gain();
  for (int l = 0; l < 12; ++l) {
    const Batch data = record(A, B, Vec::Zero(4), K, 200, 0.5, 17 + static_cast<std::uint64_t>(l));
    const QCritic cl = evaluate_q_function(data.X, data.U, data.Xn, Qd, Rd, K, QCriticOptions{});
    ASSERT_TRUE(cl.ok) << cl.reason;
    K = actor_step(K, cl, 1.0);
  }
  EXPECT_LT(rel(K, hewer.back().K), 1e-8);
}

TEST(QCritic, AnInputWithoutExplorationIsRefusedAsRankDeficient) {
  const DoubleIntegratorCase d;
  const Mat &A = d.A, &B = d.B, &Qd = d.Qd, &Rd = d.Rd;
  Batch b = record(A, B, Vec::Zero(4), table2_gain(), 200, 0.5, 19);
  // Input 1 follows the gain exactly: its products with the state are combinations of the state's.
  b.U.row(0) = -table2_gain().row(0) * b.X;
  for (int k = 0; k < 200; ++k) b.Xn.col(k) = A * b.X.col(k) + B * b.U.col(k);
  const QCritic c = evaluate_q_function(b.X, b.U, b.Xn, Qd, Rd, table2_gain(), QCriticOptions{});
  EXPECT_FALSE(c.ok);
  EXPECT_NE(c.reason.find("rank"), std::string::npos) << c.reason;
}

}  // namespace
}  // namespace flexarm
