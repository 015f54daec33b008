// The learners of `flexarm learn`: with exact data each reproduces the model-based Newton (Kleinman /
// Hewer) iterates iterate by iterate and reaches the Riccati solution; the published off-policy run of
// Jiang & Jiang (engine, 6 states) is reproduced; bad input is refused with a message naming the key.
#include "flexarm/learning/learn_job.hpp"

#include <gtest/gtest.h>

#include "test_support.hpp"

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include <nlohmann/json.hpp>
#include <unsupported/Eigen/MatrixFunctions>

#include "flexarm/core/error.hpp"
#include "flexarm/learning_job/learn_problem.hpp"

namespace flexarm {
namespace {

namespace fs = std::filesystem;

using testing::shared_data;

/// The paper's joint error dynamics: two double integrators, x = [e1, e2, de1, de2], Q = R = I.
RiccatiProblem double_integrator() {
  RiccatiProblem p;
  p.A = Mat::Zero(4, 4);
  p.A.topRightCorner(2, 2) = Mat::Identity(2, 2);
  p.B = Mat::Zero(4, 2);
  p.B.bottomRows(2) = Mat::Identity(2, 2);
  p.Q = Mat::Identity(4, 4);
  p.R = Mat::Identity(2, 2);
  return p;
}

/// A stabilising gain far from the optimum: Kp = 4.5, Kd = 5.5 per joint (the paper's Table II).
Mat table2_gain() {
  Mat K = Mat::Zero(2, 4);
  K(0, 0) = K(1, 1) = 4.5;
  K(0, 2) = K(1, 3) = 5.5;
  return K;
}

LearnProblem exact_problem(LearnAlgorithm a) {
  LearnProblem lp;
  lp.name = "test";
  lp.plant = double_integrator();
  lp.sample_time = 0.1;
  lp.K0 = table2_gain();
  lp.x0 = Vec::Ones(4);
  lp.algorithms = {a};
  lp.exploration.kind = Exploration::Kind::kGaussian;  // piecewise constant: exact data
  lp.exploration.substeps = 2;
  lp.probing.kind = Exploration::Kind::kGaussian;
  lp.settings.interval = 0.1;
  lp.settings.max_iterations = 12;
  return lp;
}

void expect_reproduces_newton(const LearnReport& r, double iterate_tol, double final_tol) {
  SCOPED_TRACE(std::string(to_string(r.algorithm)) + ": " + r.trace.status_text());
  ASSERT_TRUE(r.reference.ok()) << r.reference.message;
  ASSERT_TRUE(r.trace.ok()) << r.trace.status_text();
  ASSERT_GE(r.trace.iterates.size(), 3u);
  for (size_t l = 0; l < r.checks.size() && l < r.model_iterates.size(); ++l) {
    EXPECT_LE(r.checks[l].rel_dev_P, iterate_tol) << "iterate " << l + 1;
    EXPECT_LE(r.checks[l].rel_dev_K, iterate_tol) << "iterate " << l + 1;
    EXPECT_TRUE(r.checks[l].stabilizing) << "iterate " << l + 1;
  }
  EXPECT_LE(r.rel_err_P, final_tol);
  EXPECT_LE(r.rel_err_K, final_tol);
  EXPECT_TRUE(r.ok) << r.verdict;
}

TEST(LinearPlant, ExactIntervalIntegralsAgreeWithCvode) {
  // Van Loan's block exponential and CVODE on the augmented ODE are independent routes to the same
  // interval data (x(T), int x x^T, int x u^T), with and without a discount weight.
  const RiccatiProblem p = double_integrator();
  const Mat K = table2_gain();
  Vec x(4);
  x << 1.0, -0.5, 0.3, 2.0;
  for (double alpha : {0.0, 0.7}) {
    Exploration none;
    none.kind = Exploration::Kind::kNone;
    Exploration zero_sines;
    zero_sines.kind = Exploration::Kind::kMultiSine;
    zero_sines.amplitude = 0.0;
    LinearPlant exact(true, p.A, p.B, alpha, none, 1), ode(true, p.A, p.B, alpha, zero_sines, 1);
    const IntervalData a = exact.interval(x, K, 0.37), b = ode.interval(x, K, 0.37);
    ASSERT_TRUE(a.ok() && b.ok()) << b.error;
    FLEXARM_EXPECT_MATRIX_NEAR(a.x1, b.x1, 1e-10 * a.x1.norm()) << alpha;
    FLEXARM_EXPECT_MATRIX_NEAR(a.x_end, b.x_end, 1e-10 * a.x_end.norm()) << alpha;
    FLEXARM_EXPECT_MATRIX_NEAR(a.Ixx, b.Ixx, 1e-10 * a.Ixx.norm()) << alpha;
    FLEXARM_EXPECT_MATRIX_NEAR(a.Ixu, b.Ixu, 1e-10 * a.Ixu.norm()) << alpha;
    // The closed-loop end point is the matrix exponential's.
    const Mat Phi = ((p.A - p.B * K) * 0.37).exp();
    FLEXARM_EXPECT_MATRIX_NEAR(a.x_end, Phi * x, 1e-13 * x.norm());
  }
}

TEST(Learners, ExactDataReproduceTheNewtonIteratesAndReachTheRiccatiSolution) {
  for (auto a : {LearnAlgorithm::kLsPi, LearnAlgorithm::kRlsPi, LearnAlgorithm::kQLearning, LearnAlgorithm::kIrl,
                 LearnAlgorithm::kOffPolicy}) {
    const LearnJob job = run_learning(exact_problem(a));
    ASSERT_EQ(job.reports.size(), 1u);
    expect_reproduces_newton(job.reports[0], 1e-8, 1e-10);
  }
  // One trajectory from x0 instead of fresh random states (irl always resets: it has no exploration).
  for (auto a : {LearnAlgorithm::kLsPi, LearnAlgorithm::kQLearning, LearnAlgorithm::kOffPolicy}) {
    LearnProblem lp = exact_problem(a);
    lp.settings.resets = false;
    expect_reproduces_newton(run_learning(lp).reports[0], 1e-8, 1e-10);
  }
}

/// The learner's coordinates where the cost does not weigh a state: Q weighs only the joint angles of
/// the double integrator (rates unweighted: still detectable), so those scales come from the closed-loop
/// Gramian under K0; the job still reaches the DARE and maps the iterates back.
TEST(Learners, ScaledCoordinatesOfStatesTheCostDoesNotWeighComeFromTheGramian) {
  LearnProblem lp = exact_problem(LearnAlgorithm::kQLearning);
  lp.plant.Q = Eigen::Vector4d(1.0, 1.0, 0.0, 0.0).asDiagonal();
  const LearnJob job = run_learning(lp);
  const LearnReport& r = job.reports[0];
  EXPECT_TRUE(r.ok) << r.verdict;
  ASSERT_EQ(r.x_scale.size(), 4);
  const RiccatiProblem& q = r.problem;  // the sampled problem: Qd = Q T
  EXPECT_NEAR(r.x_scale(0), 1.0 / std::sqrt(q.Q(0, 0)), 1e-12);
  // The rate scales: the RMS of the rates under K0 driven by probing of the inputs' scale.
  const Vec us = q.R.diagonal().cwiseSqrt().cwiseInverse();
  const Mat Acl = q.A - q.B * lp.K0, Bu = q.B * us.asDiagonal();
  Mat G = Mat::Zero(4, 4);
  for (int k = 0; k < 20000; ++k) G = Acl * G * Acl.transpose() + Bu * Bu.transpose();
  for (int i : {2, 3}) EXPECT_NEAR(r.x_scale(i), std::sqrt(G(i, i)), 1e-6 * std::sqrt(G(i, i))) << i;
  // Switched off, the problem's coordinates.
  lp.auto_scaling = false;
  EXPECT_EQ(run_learning(lp).reports[0].x_scale.size(), 0);
}

TEST(Learners, DiscountedProblemsAreCheckedAgainstTheDiscountedRiccatiEquation) {
  for (auto a : {LearnAlgorithm::kQLearning, LearnAlgorithm::kIrl, LearnAlgorithm::kOffPolicy}) {
    LearnProblem lp = exact_problem(a);
    lp.plant.discount_rate = 0.5;
    const LearnJob job = run_learning(lp);
    const LearnReport& r = job.reports[0];
    expect_reproduces_newton(r, 1e-8, 1e-10);
    // The discounted solution differs from the undiscounted one by far more than the tolerance.
    const RiccatiResult undiscounted = solve_riccati(
        learns_continuous_time(a) ? double_integrator() : [&] {
          RiccatiProblem q = r.problem;
          q.discount = 1.0;
          return q;
        }());
    EXPECT_GT((r.trace.iterates.back().P - undiscounted.X).norm(), 1e-2 * undiscounted.X.norm());
  }
}

TEST(Learners, TheGradientCriticOfThePaperFollowsTheSameIteratesWithFarMoreSamples) {
  // A discrete plant whose TD regression is well conditioned (stable A, i.i.d. probing): the paper's
  // gradient rule (20) then converges, to the same Hewer iterates as least squares.
  LearnProblem lp;
  lp.name = "gradient";
  lp.plant.domain = TimeDomain::kDiscrete;
  lp.plant.A = Mat::Zero(2, 2);
  lp.plant.A << 0.5, 0.2, -0.1, 0.3;
  lp.plant.B = Mat::Identity(2, 2);
  lp.plant.Q = Mat::Identity(2, 2);
  lp.plant.R = Mat::Identity(2, 2);
  lp.plant.discount = 0.9;
  lp.K0 = Mat::Zero(2, 2);
  lp.x0 = Vec::Ones(2);
  lp.settings.max_iterations = 4;
  lp.settings.gradient_gain = 0.05;  // the rule is stable for Gamma |phi|^2 < 2
  lp.settings.gradient_tol = 1e-11;
  lp.settings.gradient_max_samples = 400000;
  lp.algorithms = {LearnAlgorithm::kActorCritic, LearnAlgorithm::kLsPi};
  const LearnJob job = run_learning(lp);
  const LearnReport& g = job.reports[0];
  const LearnReport& ls = job.reports[1];
  ASSERT_TRUE(g.trace.ok()) << g.trace.status_text();
  ASSERT_TRUE(ls.trace.ok()) << ls.trace.status_text();
  ASSERT_EQ(g.trace.iterates.size(), 4u);
  for (size_t l = 0; l < g.checks.size(); ++l) {
    EXPECT_LE(g.checks[l].rel_dev_P, 1e-6) << "iterate " << l + 1;
    EXPECT_LE(ls.checks[l].rel_dev_P, 1e-12) << "iterate " << l + 1;
  }
  EXPECT_GT(g.trace.iterates.front().samples, 50 * ls.trace.iterates.front().samples);
}

TEST(Learners, RankDeficientDataAreRefusedNotUsed) {
  // Q-learning without exploration: u = -K x makes the regression rank deficient.
  LearnProblem lp = exact_problem(LearnAlgorithm::kQLearning);
  lp.probing.kind = Exploration::Kind::kNone;
  const LearnJob job = run_learning(lp);
  const LearnReport& r = job.reports[0];
  EXPECT_FALSE(r.trace.ok());
  EXPECT_FALSE(r.ok);
  EXPECT_TRUE(r.trace.iterates.empty());
  EXPECT_NE(r.trace.status_text().find("rank"), std::string::npos) << r.trace.status_text();
}

TEST(Learners, BadInputIsRefusedWithTheKey) {
  auto expect_error = [](const LearnProblem& lp, const std::string& key) {
    try {
      run_learning(lp);
      ADD_FAILURE() << "no error for " << key;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
    }
  };
  LearnProblem lp = exact_problem(LearnAlgorithm::kOffPolicy);
  lp.K0 = Mat::Zero(2, 4);  // the double integrator is not asymptotically stable
  expect_error(lp, "initial_gain_K0");
  lp = exact_problem(LearnAlgorithm::kOffPolicy);
  lp.plant.B = Mat::Zero(3, 2);
  expect_error(lp, "'B'");
  lp = exact_problem(LearnAlgorithm::kOffPolicy);
  lp.settings.samples = 10;  // 10 + 8 unknowns
  expect_error(lp, "learn.samples");
  lp = exact_problem(LearnAlgorithm::kQLearning);
  lp.K0 = Mat::Zero(3, 4);
  expect_error(lp, "initial_gain_K0");
}

TEST(Learners, JiangEngineOffPolicyRunReproducesThePublishedGains) {
  const fs::path f = shared_data() / "rl" / "jiang_radpbook_ch2ex2_engine.json";
  FLEXARM_REQUIRE_DATA(f);
  LearnProblem lp = load_learn_problem(f.string());
  // The case's settings: K0 = 0, one trajectory from x0 of N = 100 intervals of T = 0.01 s, 100 sines
  // per input. On 1 s of data the slow third state barely moves and the regression has condition
  // ~1e11: numerically rank deficient in double precision, so it is refused (the collection's README:
  // "the data matrix can be numerically rank deficient, so check the rank").
  EXPECT_EQ(lp.settings.samples, 100);
  EXPECT_DOUBLE_EQ(lp.settings.interval, 0.01);
  EXPECT_FALSE(lp.settings.resets);
  EXPECT_TRUE(lp.K0.isZero());
  {
    const LearnJob job = run_learning(lp);
    ASSERT_EQ(job.reports.size(), 1u);
    const LearnReport& r = job.reports[0];
    EXPECT_EQ(r.algorithm, LearnAlgorithm::kOffPolicy);
    EXPECT_FALSE(r.ok);
    EXPECT_NE(r.trace.status_text().find("rank"), std::string::npos) << r.trace.status_text();
  }
  // The same learner, batch size and interval, with each interval from a fresh random state: the
  // published run is reproduced.
  lp.settings.resets = true;
  lp.settings.reset_scale = 10.0;
  const LearnJob job = run_learning(lp);
  const LearnReport& r = job.reports[0];
  ASSERT_TRUE(r.trace.ok()) << r.trace.status_text();
  std::ifstream in(f);
  const nlohmann::json j = nlohmann::json::parse(in);
  auto mat = [](const nlohmann::json& a) {
    Mat M(a.size(), a[0].size());
    for (size_t i = 0; i < a.size(); ++i)
      for (size_t k = 0; k < a[0].size(); ++k) M(i, k) = a[i][k].get<double>();
    return M;
  };
  const auto& printed = j.at("printed_output");
  for (int l = 1; l <= 3; ++l) {
    ASSERT_GE(r.trace.iterates.size(), static_cast<size_t>(l));
    // The exact Kleinman iterate from K0 = 0, to round-off ...
    EXPECT_LE(r.checks[l - 1].rel_dev_K, 1e-8) << "K_" << l;
    // ... which the published run printed to 4 decimals with its own data error (<= 1.5e-3, README).
    const Mat Kp = mat(printed.at("K_sequence").at("K_" + std::to_string(l)));
    EXPECT_LE((r.trace.iterates[l - 1].K - Kp).cwiseAbs().maxCoeff(), 2e-3) << "K_" << l;
  }
  // The learned gain is MATLAB's optimal one to its 4 printed decimals, and the Riccati solution here.
  const Mat Kopt = mat(printed.at("K_opt_matlab_lqr"));
  EXPECT_LE((r.trace.iterates.back().K - Kopt).cwiseAbs().maxCoeff(), 1e-4);
  EXPECT_LE(r.rel_err_K, 1e-8) << r.verdict;
  EXPECT_LE(r.rel_err_P, 1e-8) << r.verdict;
}

}  // namespace
}  // namespace flexarm
