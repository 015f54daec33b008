// The NLopt adapter of the gain search: known minima with local and global algorithms, failed
// evaluations recorded (never an abort), seeds that reproduce a stochastic search, log-scaled
// variables, and bad settings refused up front.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "flexarm/core/error.hpp"
#include "flexarm/tuning/optimizer.hpp"

#include "test_support.hpp"

namespace flexarm {
namespace {

/// Branin on [-5, 10] x [0, 15]: three global minima of value 10 (1 - 1/(8 pi)) + ... = 0.397887.
double branin(const Vec& x) {
  const double a = 1, b = 5.1 / (4 * M_PI * M_PI), c = 5 / M_PI, r = 6, s = 10, t = 1 / (8 * M_PI);
  return a * std::pow(x(1) - b * x(0) * x(0) + c * x(0) - r, 2) + s * (1 - t) * std::cos(x(0)) + s;
}
constexpr double kBraninMin = 0.39788735772973816;

SearchSpace box(std::initializer_list<double> lo, std::initializer_list<double> hi) {
  SearchSpace sp;
  sp.lower = Eigen::Map<const Vec>(lo.begin(), static_cast<Eigen::Index>(lo.size()));
  sp.upper = Eigen::Map<const Vec>(hi.begin(), static_cast<Eigen::Index>(hi.size()));
  return sp;
}

TEST(Optimizer, LocalAlgorithmsFindTheMinimumOfAQuadratic) {
  const Vec xs = (Vec(3) << 0.3, -1.2, 2.5).finished();
  const auto f = [&](const Vec& x) { return (x - xs).squaredNorm() + 0.5 * std::pow(x(0) - xs(0) + x(1) - xs(1), 2); };
  for (const char* alg : {"LN_BOBYQA", "LN_COBYLA", "LN_SBPLX", "LN_NELDERMEAD"}) {
    SCOPED_TRACE(alg);
    OptimizerSettings s;
    s.algorithm = alg;
    s.max_evaluations = 3000;
    s.xtol_rel = 1e-10;
    const auto r = minimize(f, Vec::Zero(3), box({-5, -5, -5}, {5, 5, 5}), s);
    ASSERT_TRUE(r.found);
    FLEXARM_EXPECT_MATRIX_NEAR(r.best_x, xs, 1e-5) << r.nlopt_result;
    EXPECT_EQ(r.evaluations, static_cast<int>(r.history.size()));
  }
}

TEST(Optimizer, GlobalAlgorithmsFindTheBraninMinimum) {
  for (const char* alg : {"GN_DIRECT_L", "GN_CRS2_LM", "GN_ISRES", "GN_ESCH", "G_MLSL_LDS"}) {
    SCOPED_TRACE(alg);
    OptimizerSettings s;
    s.algorithm = alg;
    s.max_evaluations = std::string(alg) == "GN_ESCH" || std::string(alg) == "GN_ISRES" ? 20000 : 3000;
    s.xtol_rel = 0;  // run to the evaluation budget
    const auto r = minimize(branin, (Vec(2) << 0, 0).finished(), box({-5, 0}, {10, 15}), s);
    ASSERT_TRUE(r.found);
    EXPECT_NEAR(r.best_value, kBraninMin, 1e-3) << r.nlopt_result;
  }
}

// Every name the job reader could accept: it runs (a point inside the bounds, the budget kept, every
// evaluation recorded) or is refused up front with an InputError that names it, never a crash (the MLSL
// family without a local optimiser and the augmented Lagrangians crashed inside NLopt; GN_AGS, which this
// NLopt build cannot run, evaluated nothing and crashed the summary).
TEST(Optimizer, EveryNloptAlgorithmRunsOrIsRefusedUpFront) {
  const Vec xs = (Vec(2) << 0.3, -1.2).finished();
  const auto f = [&](const Vec& x) { return (x - xs).squaredNorm(); };
  const auto names = search_algorithm_names();
  ASSERT_GE(names.size(), 40u);
  int ran = 0;
  for (const auto& name : names) {
    SCOPED_TRACE(name);
    OptimizerSettings s;
    s.algorithm = name;
    s.max_evaluations = 60;
    try {
      validate_settings(s);
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(name), std::string::npos) << e.what();
      const bool refused_kind = name.rfind("LD_", 0) == 0 || name.rfind("GD_", 0) == 0 ||
                                name.find("AUGLAG") != std::string::npos ||
                                std::string(e.what()).find("cannot run it") != std::string::npos;
      EXPECT_TRUE(refused_kind) << "a derivative-free algorithm refused: " << e.what();
      continue;
    }
    const auto r = minimize(f, Vec::Zero(2), box({-5, -5}, {5, 5}), s);
    ++ran;
    ASSERT_TRUE(r.found) << r.nlopt_result;
    EXPECT_LE(r.evaluations, 60) << r.nlopt_result;  // the adapter keeps the budget (the original DIRECT overshot)
    ASSERT_EQ(r.history.size(), static_cast<size_t>(r.evaluations));
    EXPECT_TRUE((r.best_x.array() >= -5).all() && (r.best_x.array() <= 5).all());
    EXPECT_LE(r.best_value, f(Vec::Zero(2)));
  }
  EXPECT_GE(ran, 20);
  OptimizerSettings mlsl;
  mlsl.algorithm = "GN_MLSL_LDS";
  mlsl.local_algorithm = "GN_DIRECT_L";
  EXPECT_THROW(validate_settings(mlsl), InputError) << "a global local_algorithm";
}

TEST(Optimizer, AnOutputErrorStopsTheSearchInsteadOfScoringAFailure) {
  // A result that cannot be written (the journal on a full disk) is not a failed evaluation: the search
  // stops at once and the error reaches the caller, through NLopt's C frames' boundary.
  int calls = 0;
  const auto f = [&](const Vec& x) {
    if (++calls == 7) throw OutputError("journal.jsonl: cannot write the journal: No space left on device");
    return x.squaredNorm();
  };
  OptimizerSettings s;
  s.algorithm = "LN_BOBYQA";
  s.max_evaluations = 100;
  try {
    (void)minimize(f, (Vec(2) << 1, 1).finished(), box({-2, -2}, {2, 2}), s);
    FAIL() << "the OutputError was swallowed";
  } catch (const OutputError& e) {
    EXPECT_NE(std::string(e.what()).find("No space left"), std::string::npos);
  }
  EXPECT_EQ(calls, 7);  // nothing evaluated after it
}

TEST(Optimizer, FailedEvaluationsAreRecordedAndTheSearchGoesOn) {
  // The objective throws on half of the box (a simulation that fails there) and returns NaN on a strip.
  const auto f = [](const Vec& x) {
    if (x(0) > 0.5) throw std::runtime_error("integrator failure at t = 3.2 s");
    if (std::abs(x(1) - 0.9) < 0.05) return std::nan("");
    return std::pow(x(0) + 1, 2) + std::pow(x(1) - 0.2, 2);
  };
  OptimizerSettings s;
  s.algorithm = "GN_DIRECT_L";
  s.max_evaluations = 600;
  s.xtol_rel = 0;
  const auto r = minimize(f, (Vec(2) << 0, 0).finished(), box({-2, -2}, {2, 2}), s);
  ASSERT_TRUE(r.found);
  EXPECT_NEAR(r.best_x(0), -1.0, 1e-2);
  EXPECT_NEAR(r.best_x(1), 0.2, 1e-2);
  EXPECT_GT(r.failures, 0);
  bool saw_throw = false, saw_nan = false;
  for (const auto& e : r.history) {
    if (e.ok) continue;
    EXPECT_EQ(e.value, s.failure_value);
    saw_throw = saw_throw || e.reason.find("integrator failure") != std::string::npos;
    saw_nan = saw_nan || e.reason.find("nan") != std::string::npos;
  }
  EXPECT_TRUE(saw_throw);
  EXPECT_TRUE(saw_nan);
  EXPECT_EQ(r.outcome().code, "ok") << r.nlopt_result;
  EXPECT_EQ(r.outcome().message, r.nlopt_result);
}

TEST(Optimizer, ASearchWithoutOneSuccessfulEvaluationIsNotOk) {
  const auto f = [](const Vec&) -> double { throw std::runtime_error("every simulation fails"); };
  OptimizerSettings s;
  s.algorithm = "LN_BOBYQA";
  s.max_evaluations = 20;
  const auto r = minimize(f, (Vec(2) << 0, 0).finished(), box({-2, -2}, {2, 2}), s);
  EXPECT_FALSE(r.found);
  EXPECT_EQ(r.outcome().code, "no_successful_evaluation");
  EXPECT_EQ(r.outcome().message, r.nlopt_result);
}

TEST(Optimizer, TheSeedReproducesAStochasticSearch) {
  OptimizerSettings s;
  s.algorithm = "GN_CRS2_LM";
  s.max_evaluations = 300;
  s.xtol_rel = 0;
  s.seed = 42;
  const auto a = minimize(branin, (Vec(2) << 0, 0).finished(), box({-5, 0}, {10, 15}), s);
  const auto b = minimize(branin, (Vec(2) << 0, 0).finished(), box({-5, 0}, {10, 15}), s);
  s.seed = 43;
  const auto c = minimize(branin, (Vec(2) << 0, 0).finished(), box({-5, 0}, {10, 15}), s);
  ASSERT_EQ(a.history.size(), b.history.size());
  for (size_t i = 0; i < a.history.size(); ++i) EXPECT_EQ(a.history[i].x, b.history[i].x) << i;
  bool differs = false;
  for (size_t i = 0; i < std::min(a.history.size(), c.history.size()); ++i) differs = differs || a.history[i].x != c.history[i].x;
  EXPECT_TRUE(differs);
}

TEST(Optimizer, LogScaledVariablesReachAnOptimumDecadesBelowTheStart) {
  // minimum at x = 1e-4 in [1e-7, 1], from a start at 0.5: decades away, one unit in log terms.
  const auto f = [](const Vec& x) { return std::pow(std::log10(x(0)) + 4, 2); };
  SearchSpace sp = box({1e-7}, {1});
  sp.log_scale = {true};
  OptimizerSettings s;
  s.max_evaluations = 200;
  const auto r = minimize(f, (Vec(1) << 0.5).finished(), sp, s);
  EXPECT_NEAR(std::log10(r.best_x(0)), -4.0, 1e-4);
}

TEST(Optimizer, BadSettingsAreRefusedBeforeAnyEvaluation) {
  int calls = 0;
  const auto f = [&](const Vec&) { return static_cast<double>(++calls); };
  OptimizerSettings s;
  s.algorithm = "LN_NOPE";
  EXPECT_THROW(minimize(f, Vec::Zero(1), box({-1}, {1}), s), InputError);
  s.algorithm = "LD_LBFGS";  // needs gradients
  EXPECT_THROW(minimize(f, Vec::Zero(1), box({-1}, {1}), s), InputError);
  s.algorithm = "LN_BOBYQA";
  EXPECT_THROW(minimize(f, Vec::Zero(1), box({1}, {1}), s), InputError);     // empty bounds
  EXPECT_THROW(minimize(f, Vec::Ones(1) * 3, box({-1}, {1}), s), InputError);  // infeasible start
  SearchSpace sp = box({0}, {1});
  sp.log_scale = {true};
  EXPECT_THROW(minimize(f, Vec::Ones(1) * 0.5, sp, s), InputError);  // log with lower = 0
  EXPECT_EQ(calls, 0);
}

}  // namespace
}  // namespace flexarm
