// The gain search (issue #7): objective terms and the stability constraint against closed forms, the
// job file and its refusals, the evaluator's invariants (thread-count independence, penalties), known
// optima found by a local and a global algorithm, an active constraint respected at the optimum, and
// the journal replay that makes --resume and merge exact.
#include <gtest/gtest.h>

#include "flexarm/control/modal_lqr.hpp"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <optional>
#include <set>
#include <sstream>

#include <Eigen/Eigenvalues>
#include <fmt/format.h>

#include "flexarm/core/error.hpp"
#include "flexarm/schema/problem_keys.hpp"
#include "flexarm/model/arm_dynamics.hpp"
#include "flexarm/schema/problem_setup.hpp"
#include "flexarm/riccati/riccati.hpp"
#include "flexarm/simulation/simulator.hpp"
#include "flexarm/tuning_job/run_terms.hpp"
#include "flexarm/tuning_job/tune_output.hpp"
#include "flexarm/tuning_job/tune_search.hpp"

#include "test_support.hpp"

namespace flexarm {
namespace {

const std::string kTuneDir = std::string(FLEXARM_SOURCE_DIR) + "/problems/tune";

std::string read(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << "test setup: '" << from << "' not in the job";
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

/// The known-optimum job (rigid arm, computed torque, LQR-equivalent cost), optionally edited.
TuneJob lqr_job(const std::vector<std::pair<std::string, std::string>>& edits = {}) {
  std::string text = read(kTuneDir + "/rigid_ct_lqr.yaml");
  for (const auto& [a, b] : edits) text = replaced(text, a, b);
  return load_tune_job_text(text, "rigid_ct_lqr.yaml", kTuneDir);
}

constexpr double kT = 1e-3;  // the job's control period
const double kSqrt3 = std::sqrt(3.0);

Problem with_gains(const Problem& p, double kp, double kd) {
  return with_problem_values(p, {{"controllers.ct_pid.kp[0]", kp}, {"controllers.ct_pid.kp[1]", kp},
                                 {"controllers.ct_pid.kd[0]", kd}, {"controllers.ct_pid.kd[1]", kd}});
}

TEST(RunTerms, StabilityOfTheRigidComputedTorqueLoopIsThatOfTheSampledDoubleIntegrator) {
  // Exact inversion makes each joint e'' = -kp e - kd e' under a zero-order hold: the sampled loop is
  // [1 T; 0 1] - [T^2/2; T][kp kd]. Its spectral radius, from 2x2 algebra, must equal what flexarm
  // gets from the whole arm linearised, sampled by a matrix exponential and closed through the
  // controller's differenced torque map.
  const TuneJob job = lqr_job();
  for (const auto& [kp, kd] : {std::pair{3.0, 3.0}, std::pair{1.0, kSqrt3}, std::pair{400.0, 5.0}, std::pair{1e4, 2500.0}}) {
    SCOPED_TRACE(::testing::Message() << "kp " << kp << " kd " << kd);
    const Problem p = with_gains(job.scenarios[0].problem, kp, kd);
    const ArmModel model(p.plant);
    auto c = make_controller("ct_pid", p, model);
    const double rho = closed_loop_spectral_radius(model, simulation_setup(p, model), *c);
    Eigen::Matrix2d F;
    F << 1 - kT * kT / 2 * kp, kT - kT * kT / 2 * kd, -kT * kp, 1 - kT * kd;
    const double expected = F.eigenvalues().cwiseAbs().maxCoeff();
    EXPECT_NEAR(rho, expected, 1e-9 * expected);
  }
}

TEST(RunTerms, StabilityOfThePaperPdLoopEndsAtJointTwosSampledDataLimit) {
  // docs/MODEL.md: at high frequency joint 2 sees the apparent inertia J = 1/(B^-1)_22, so a derivative
  // gain held for T is stable only while kd2 T / J < 2. The linearised sampled loop of the whole arm
  // must lose stability there (the estimate neglects joint 1's loop and the modes' coupling: 2 %).
  const Problem base = load_problem(std::string(FLEXARM_SOURCE_DIR) + "/problems/paper.yaml");
  auto rho = [&](double kd2) {
    const Problem p = with_problem_values(base, {{"controllers.pd.kd[1]", kd2}});
    const ArmModel model(p.plant);
    auto c = make_controller("pd", p, model);
    return closed_loop_spectral_radius(model, simulation_setup(p, model), *c);
  };
  const ArmModel model(base.plant);
  Mat B(model.nq(), model.nq());
  mass_matrix(model.nominal_inertia(), Vec::Zero(model.nq()), B);
  const double limit = 2.0 / B.inverse()(1, 1) / base.simulation.control_period;
  double lo = 0.2, hi = 1.0;
  ASSERT_LT(rho(lo), 1.0);  // the paper problem's kd2 = 0.2 is stable
  ASSERT_GT(rho(hi), 1.0);
  for (int i = 0; i < 30; ++i) (rho(0.5 * (lo + hi)) < 1.0 ? lo : hi) = 0.5 * (lo + hi);
  EXPECT_NEAR(lo, limit, 0.02 * limit) << "crossing " << lo << ", estimate " << limit;
}

TEST(RunTerms, IntegralsOfTheRigidLoopAgreeWithLyapunovEquations) {
  // From e(0) = e0: int e^2 = x0' L x0 with A' L + L A + C = 0, A = [0 1; -kp -kd], for C = diag(1, 0)
  // (ise_joint), diag(0, 1) (ise_joint_rate) and [kp kd]'[kp kd] (ise_joint_accel). Sampling at 1 ms
  // and the trapezoidal rule move them by O(T): 0.5 % is the stated tolerance.
  const TuneJob job = lqr_job();
  const double kp = 3, kd = 3;
  const Problem p = with_gains(job.scenarios[0].problem, kp, kd);  // q0 = (0.1, -0.1), at rest
  const ArmModel model(p.plant);
  auto c = make_controller("ct_pid", p, model);
  const SimulationSetup setup = simulation_setup(p, model);
  const SimulationResult run = simulate(model, setup, *c);
  ASSERT_TRUE(run.ok()) << run.message;
  const auto terms = objective_terms(run, model, setup, p.settling_band_rad);
  Mat A(2, 2);
  A << 0, 1, -kp, -kd;
  Mat Cacc(2, 2);
  Cacc << kp * kp, kp * kd, kp * kd, kd * kd;
  const std::vector<std::pair<std::string, Mat>> cases = {
      {"ise_joint", (Mat(2, 2) << 1, 0, 0, 0).finished()},
      {"ise_joint_rate", (Mat(2, 2) << 0, 0, 0, 1).finished()},
      {"ise_joint_accel", Cacc}};
  for (const auto& [name, C] : cases) {
    const auto L = solve_lyapunov(A, C);
    ASSERT_TRUE(L.has_value());
    const double expected = 2 * 0.1 * 0.1 * (*L)(0, 0);  // x0 = (|e0|, 0) = (0.1, 0) on each of two joints
    EXPECT_NEAR(terms.at(name), expected, 5e-3 * expected) << name;
  }
  EXPECT_EQ(terms.at("rms_tip_deflection"), 0.0);  // rigid links do not deflect
  EXPECT_EQ(terms.at("settling"), 0.0);            // no payload step
  EXPECT_GT(terms.at("ise_tip"), 0.0);
  EXPECT_GT(terms.at("effort"), 0.0);
}

TEST(TuneJob, ResolvedYamlReadsBackToTheSameJob) {
  for (const char* file : {"rigid_ct_lqr.yaml", "paper_ct_pid.yaml"}) {
    SCOPED_TRACE(file);
    const TuneJob job = load_tune_job(kTuneDir + "/" + file);
    const std::string text = to_yaml(job);
    const TuneJob again = load_tune_job_text(text, "resolved", kTuneDir);
    EXPECT_EQ(to_yaml(again), text);
    EXPECT_EQ(again.initial_point(), job.initial_point());
    ASSERT_EQ(again.scenarios.size(), job.scenarios.size());
    auto body = [](const Problem& p) {  // the resolved problem without its "read from" comment
      const std::string y = to_yaml(p);
      return y.substr(y.find('\n'));
    };
    for (size_t s = 0; s < job.scenarios.size(); ++s)
      EXPECT_EQ(body(again.scenarios[s].problem), body(job.scenarios[s].problem));
  }
  const TuneJob paper = load_tune_job(kTuneDir + "/paper_ct_pid.yaml");
  ASSERT_EQ(paper.scenarios.size(), 3u);
  EXPECT_TRUE(paper.scenarios[0].problem.payload_schedule.empty());        // no pick-up
  EXPECT_EQ(paper.scenarios[1].problem.payload_schedule.size(), 2u);       // the paper's
  EXPECT_DOUBLE_EQ(paper.scenarios[2].problem.payload_schedule[0].payload.mass, 0.657);
  EXPECT_DOUBLE_EQ(paper.variables[0].initial, 100.0);  // Table II, from the problem
  EXPECT_DOUBLE_EQ(paper.variables[4].initial, 0.0);
}

TEST(TuneJob, AGridCrossesEveryScenarioWithEveryCombination) {
  const TuneJob job = lqr_job({{"objective:", "grid: {plant.payload.mass: [0.1, 0.2, 0.3], \"plant.hubs[1].mass\": [1, 2]}\nobjective:"}});
  ASSERT_EQ(job.scenarios.size(), 2u * 3u * 2u);
  std::set<std::string> names;
  for (const auto& s : job.scenarios) names.insert(s.name);
  EXPECT_EQ(names.size(), job.scenarios.size());
  EXPECT_EQ(job.scenarios[5].name, "offset/plant.payload.mass=0.3,plant.hubs[1].mass=2");
  EXPECT_DOUBLE_EQ(job.scenarios[5].problem.plant.payload.mass, 0.3);
  EXPECT_DOUBLE_EQ(job.scenarios[5].problem.plant.hubs[1].mass, 2.0);
  EXPECT_DOUBLE_EQ(job.scenarios[6].problem.qdot0[0], 0.1);  // the second scenario's own overlay is kept
}

// Sampled uncertainty: every scenario at the same seeded draws, each inside its distribution's range,
// the controller designed on the unperturbed plant (controller_model), and the job as written reads back
// to the same scenarios (the draws are frozen in their set values, so --resume reproduces them).
TEST(TuneJob, UncertaintySamplesEveryScenarioAtTheSameSeededDraws) {
  const std::string u =
      "uncertainty: {samples: 5, seed: 11, parameters: [{key: plant.payload.mass, distribution: uniform, lower: 0.1, upper: 0.7},"
      " {key: \"plant.hubs[1].mass\", distribution: normal, std: 0.2, lower: 1.0, upper: 1.6}]}\nobjective:";
  const TuneJob job = lqr_job({{"objective:", u}});
  ASSERT_EQ(job.scenarios.size(), 2u * 5u);
  EXPECT_EQ(job.scenarios[0].name, "offset/sample1");
  EXPECT_EQ(job.scenarios[9].name, job.scenarios[5].name.substr(0, job.scenarios[5].name.find('/')) + "/sample5");
  std::set<double> masses;
  for (size_t k = 0; k < 5; ++k) {
    const Problem& a = job.scenarios[k].problem;
    const Problem& b = job.scenarios[5 + k].problem;
    EXPECT_EQ(a.plant.payload.mass, b.plant.payload.mass);  // common random numbers
    EXPECT_GE(a.plant.payload.mass, 0.1);
    EXPECT_LE(a.plant.payload.mass, 0.7);
    EXPECT_GE(a.plant.hubs[1].mass, 1.0);
    EXPECT_LE(a.plant.hubs[1].mass, 1.6);
    masses.insert(a.plant.payload.mass);
    ASSERT_TRUE(a.controller_model);
    EXPECT_EQ(a.controller_model->payload.mass, job.base.plant.payload.mass);  // designed on the nominal arm
    EXPECT_EQ(a.controller_model->hubs[1].mass, job.base.plant.hubs[1].mass);
  }
  EXPECT_EQ(masses.size(), 5u);
  const TuneJob again = load_tune_job_text(to_yaml(job), "resolved", kTuneDir);
  ASSERT_EQ(again.scenarios.size(), job.scenarios.size());
  for (size_t s = 0; s < job.scenarios.size(); ++s) {
    EXPECT_EQ(again.scenarios[s].name, job.scenarios[s].name);
    const std::string a = to_yaml(again.scenarios[s].problem), b = to_yaml(job.scenarios[s].problem);
    EXPECT_TRUE(a.substr(a.find('\n')) == b.substr(b.find('\n'))) << job.scenarios[s].name;  // past the "read from" line
  }
  // Another seed, other draws; the same seed, the same.
  EXPECT_NE(lqr_job({{"objective:", replaced(u, "seed: 11", "seed: 12")}}).scenarios[0].problem.plant.payload.mass,
            job.scenarios[0].problem.plant.payload.mass);
  EXPECT_EQ(lqr_job({{"objective:", u}}).scenarios[3].problem.plant.payload.mass, job.scenarios[3].problem.plant.payload.mass);
  // design: sampled designs on the sampled plant.
  const TuneJob sampled = lqr_job({{"objective:", replaced(u, "seed: 11,", "seed: 11, design: sampled,")}});
  EXPECT_FALSE(sampled.scenarios[0].problem.controller_model);
}

// The aggregates of scenario objectives: mean, worst, and CVaR at level alpha = the mean of the worst
// ceil(alpha S) of S.
TEST(TuneObjective, MeanWorstAndCvarOfKnownValues) {
  TuneObjective o;
  const std::vector<double> v = {3, 1, 5, 2, 4};
  EXPECT_DOUBLE_EQ(o.combine(v), 3.0);
  o.aggregate = TuneObjective::Aggregate::kWorst;
  EXPECT_DOUBLE_EQ(o.combine(v), 5.0);
  o.aggregate = TuneObjective::Aggregate::kCvar;
  o.cvar_alpha = 0.4;
  EXPECT_DOUBLE_EQ(o.combine(v), 4.5);
  o.cvar_alpha = 0.1;
  EXPECT_DOUBLE_EQ(o.combine(v), 5.0);
  o.cvar_alpha = 1.0;
  EXPECT_DOUBLE_EQ(o.combine(v), 3.0);
  o.cvar_alpha = 0.5;  // ceil(2.5) = 3 of 5
  EXPECT_DOUBLE_EQ(o.combine(v), 4.0);
}

// controller_model: a computed-torque law with the exact rigid model keeps the error at the hold's
// artefact; designed on a model without the payload the arm carries, it cannot.
TEST(ControllerModel, AComputedTorqueLawDesignedOnAnotherPayloadTracksWorse) {
  const std::string job_text = read(kTuneDir + "/rigid_ct_lqr.yaml");
  const TuneJob job = load_tune_job_text(job_text, "rigid", kTuneDir);
  Problem p = with_problem_settings(job.base, {{"trajectory", "{type: joint_move, from_deg: [0, 0], to_deg: [20, 20], t_start: 0.2, duration: 1}"},
                                               {"simulation.t_end", "3"}});
  auto rms_error = [](const Problem& pr) {
    const ArmModel model(pr.plant);
    std::optional<ArmModel> storage;
    auto c = make_controller("ct_pid", pr, design_model(pr, model, storage));
    const SimulationSetup setup = simulation_setup(pr, model);
    const SimulationResult r = simulate(model, setup, *c);
    EXPECT_TRUE(r.ok()) << r.message;
    double s = 0;
    for (const double e : r.log.values("e1")) s += e * e;
    return std::sqrt(s / static_cast<double>(r.log.rows.size()));
  };
  const double exact = rms_error(p);
  const Problem wrong = with_problem_settings(p, {{"controller_model", "{payload: {mass: 0.0}}"}});
  ASSERT_TRUE(wrong.controller_model);
  EXPECT_EQ(wrong.controller_model->payload.mass, 0.0);
  EXPECT_EQ(wrong.plant.payload.mass, p.plant.payload.mass);
  EXPECT_GT(rms_error(wrong), 10 * exact);
  // The design model must have the plant's modes (the controllers' state is the plant's).
  EXPECT_THROW(with_problem_settings(p, {{"controller_model", "{links: [{length: 0.3493, mass_per_length: 0.7597, EI: 2.69, modes: 1}, "
                                                               "{length: 0.2975, mass_per_length: 0.2659, EI: 0.4614, modes: 0}]}"}}),
               InputError);
}

TEST(TuneJob, BadJobsAreRefusedWithFileLineKeyAndValue) {
  const std::string kp0 = "{key: \"controllers.ct_pid.kp[0]\", lower: 0.1, upper: 10, log: true}";
  const std::vector<std::tuple<std::string, std::string, std::string>> cases = {
      {kp0, "{key: \"controllers.ct_pid.kq[0]\", lower: 0.1, upper: 10}", "'controllers.ct_pid.kq' is not in the problem"},
      {kp0, "{key: \"controllers.ct_pid.kp[7]\", lower: 0.1, upper: 10}", "has no item [7]"},
      {kp0, "{key: \"controllers.ct_pid.inversion\", lower: 0.1, upper: 10}", "is not a number"},
      // Issue #31: integer settings are not continuous variables.
      {kp0, "{key: \"plant.links[0].modes\", lower: 1, upper: 4}", "'plant.links[0].modes' is an integer setting"},
      {kp0, "{key: \"seed\", lower: 1, upper: 100}", "'seed' is an integer setting"},
      {kp0, "{key: \"controllers.ct_pid.kp[0]\", lower: 5, upper: 5}", "empty bounds: lower 5 is not below upper 5"},
      {kp0, "{key: \"controllers.ct_pid.kp[0]\", lower: 0, upper: 10, log: true}", "log scaling needs lower > 0"},
      {kp0, "{key: \"controllers.ct_pid.kp[0]\", lower: 0.1, upper: 10, initial: 20}", "initial value 20 is outside"},
      {kp0, "{key: \"controllers.ct_pid.kp[0]\", lower: 0.1, upper: 10, initial: 0.5, ki: 1}", "unknown key 'ki'"},
      {kp0, "{key: \"controllers.ct_pid.kp[1]\", lower: 0.1, upper: 10}", "is given twice"},
      {"ise_joint_accel: 1}", "ise_joint_accel: 1, ise_foo: 2}", "unknown objective term 'ise_foo'"},
      {"ise_joint_accel: 1}", "ise_joint_accel: -1}", "a weight must be > 0"},
      {"algorithm: LN_BOBYQA", "algorithm: LN_FOO", "'LN_FOO' is not an NLopt algorithm"},
      {"algorithm: LN_BOBYQA", "algorithm: LD_LBFGS", "needs gradients"},
      {"controller: ct_pid", "controller: adaptive", "controller 'adaptive' is not defined in the problem"},
      {"{name: push, problem: {initial_state:", "{name: offset, problem: {initial_state:", "scenario name 'offset' is used twice"},
      {"{name: push, problem: {initial_state: {q: [0, 0]", "{name: push, problem: {plant: {payload: {mass: -1}}, initial_state: {q: [0, 0]",
       "scenario 'push'"},
  };
  for (const auto& [from, to, message] : cases) {
    SCOPED_TRACE(to);
    try {
      lqr_job({{from, to}});
      ADD_FAILURE() << "accepted";
    } catch (const InputError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find(message), std::string::npos) << what;
      EXPECT_EQ(what.rfind("rigid_ct_lqr.yaml:", 0), 0u) << what;  // file:line:column first
    }
  }
}

TEST(TuneEvaluator, AnInfeasibleStartIsAnErrorNamingTheScenarioAndTheConstraint) {
  // 1 mA of current: the start's torque exceeds the actuators' limit.
  const TuneJob job = lqr_job({{"payload: {mass: 0.157, inertia: 0.0}", "payload: {mass: 0.157, inertia: 0.0}\n    actuators: {max_current: [0.001, 0.001]}"}});
  TuneEvaluator ev(job, 2);
  try {
    ev.calibrate();
    ADD_FAILURE() << "accepted";
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("scenario 'offset'"), std::string::npos) << what;
    EXPECT_NE(what.find("peak_torque"), std::string::npos) << what;
  }
}

TEST(TuneEvaluator, ResultsDoNotDependOnTheNumberOfThreads) {
  const TuneJob job = lqr_job();
  const Vec x = (Vec(4) << 1.3, 2.1, 0.7, 1.1).finished();
  TuneEvaluator one(job, 1), two(job, 2);
  one.calibrate();
  two.calibrate();
  const TuneEvaluation a = one.evaluate(x), b = two.evaluate(x);
  EXPECT_EQ(a.value, b.value);
  ASSERT_EQ(a.scenarios.size(), b.scenarios.size());
  for (size_t s = 0; s < a.scenarios.size(); ++s) EXPECT_EQ(a.scenarios[s].terms, b.scenarios[s].terms);
}

TEST(TuneEvaluator, InfeasibleAndFailedPointsScoreAboveTheStart) {
  const TuneJob job = lqr_job({{"{key: \"controllers.ct_pid.kp[0]\", lower: 0.1, upper: 10, log: true}",
                                "{key: \"controllers.ct_pid.kp[0]\", lower: 0.1, upper: 1.0e6, log: true}"},
                               {"{key: \"controllers.ct_pid.kd[1]\", lower: 0.1, upper: 10, log: true}",
                                "{key: \"controllers.ct_pid.kd[1]\", lower: 0.1, upper: 10, log: true}\n  - {key: \"controllers.ct_pid.ki[1]\", lower: 0, upper: 100}"}});
  TuneEvaluator ev(job, 2);
  const TuneEvaluation start = ev.calibrate();
  EXPECT_EQ(start.status, EvalStatus::kOk);
  EXPECT_EQ(start.value, start.objective);
  // kp = 3000 at 0.1 rad needs far more torque than the motors have (the sampled loop is stable).
  const TuneEvaluation hot = ev.evaluate((Vec(5) << 3000, 100, 3, 3, 0).finished());
  EXPECT_EQ(hot.status, EvalStatus::kInfeasible);
  EXPECT_NE(hot.reason.find("peak_torque"), std::string::npos) << hot.reason;
  EXPECT_GT(hot.value, start.value + std::abs(start.value));
  // ki >= kp kd violates Routh's condition: the problem refuses it, the evaluation fails with the reason.
  const TuneEvaluation bad = ev.evaluate((Vec(5) << 3, 3, 3, 3, 50).finished());
  EXPECT_EQ(bad.status, EvalStatus::kFailed);
  EXPECT_NE(bad.reason.find("ki"), std::string::npos) << bad.reason;
  EXPECT_DOUBLE_EQ(bad.value, start.value + 1000 * std::abs(start.value));
}

double lqr_optimum_value() { return 0.02 * kSqrt3; }  // x0' P x0 summed over two joints, P = [sqrt3 1; 1 sqrt3]

TEST(TuneEvaluator, EveryControllerOfThePaperCanBeTuned) {
  // One variable of each controller (an adaptation gain, an RL weight, a PD gain, a CT gain) on a
  // 2 s piece of the paper's scenario: the start is feasible (each controller's linearised loop grows
  // no faster than the 0.01 /s that docs/TUNING.md allows Table II's CT loop) and a search step away
  // from it simulates and scores.
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"ct_pid", "controllers.ct_pid.kd[0]"}, {"adaptive", "controllers.adaptive.gamma[0]"},
      {"rl", "controllers.rl.Q[0]"}, {"pd", "controllers.pd.kp[0]"}};
  for (const auto& [controller, key] : cases) {
    SCOPED_TRACE(controller);
    const std::string text = fmt::format(
        "problem: ../paper.yaml\ncontroller: {}\nvariables:\n  - {{key: \"{}\", lower: 0.5, upper: 200, log: true}}\n"
        "scenarios:\n  - {{name: short, problem: {{simulation: {{t_end: 2.0}}}}}}\nobjective: {{terms: {{ise_joint: 1, "
        "rms_tip_deflection: 1}}}}\nconstraints: {{max_growth_rate: 0.01}}\nsearch: {{algorithm: LN_SBPLX, max_evaluations: 2}}\n",
        controller, key);
    const TuneJob job = load_tune_job_text(text, controller + ".yaml", kTuneDir);
    TuneRunOptions opt;
    opt.threads = 1;
    const TuneResult r = run_tune(job, opt);
    EXPECT_EQ(r.status, TuneStatus::kOk);
    EXPECT_DOUBLE_EQ(r.start_point.objective, 1.0);  // normalised by itself
    EXPECT_LT(r.start_point.scenarios[0].constraints.at("stability"), 0.0);
    EXPECT_EQ(r.failed, 0);
    EXPECT_EQ(r.evaluations, 3);
  }
}

TEST(TuneSearch, LocalSearchFindsTheRiccatiGain) {
  const TuneJob job = lqr_job();
  TuneRunOptions opt;
  opt.threads = 2;
  const TuneResult r = run_tune(job, opt);
  ASSERT_EQ(r.status, TuneStatus::kOk);
  // The CARE optimum [1, sqrt 3] of every joint, and its cost; the 1 ms sampling moves it by ~0.1 %.
  for (int j : {0, 2}) {
    EXPECT_NEAR(r.best.x(j), 1.0, 5e-3);
    EXPECT_NEAR(r.best.x(j + 1), kSqrt3, 5e-3 * kSqrt3);
  }
  EXPECT_NEAR(r.best.objective, lqr_optimum_value(), 2e-3 * lqr_optimum_value());
  EXPECT_LT(r.best.objective, r.start_point.objective);
  EXPECT_EQ(r.starts.size(), 1u);
  // The comparison shows the search's own runs of the start and the best point, and they are the runs a
  // fresh simulation of those points gives (the stability check before each run changes nothing).
  for (const auto* e : {&r.start_point, &r.best})
    for (const auto& o : e->scenarios) EXPECT_TRUE(o.run) << o.name;
  TuneResult fresh = r;
  for (auto* e : {&fresh.start_point, &fresh.best})
    for (auto& o : e->scenarios) o.run.reset();
  const auto kept = compare_start_and_best(job, r, 2), simulated = compare_start_and_best(job, fresh, 2);
  ASSERT_EQ(kept.size(), simulated.size());
  for (size_t k = 0; k < kept.size(); ++k) {
    EXPECT_EQ(kept[k].name, simulated[k].name);
    EXPECT_EQ(kept[k].result.log.rows, simulated[k].result.log.rows) << kept[k].name;
  }
}

TEST(TuneSearch, GlobalSearchFindsTheRiccatiGain) {
  // DIRECT-L over joint 1's gains in a box whose centre is not the optimum (joint 2 held at it).
  const TuneJob job = lqr_job({{"{key: \"controllers.ct_pid.kp[0]\", lower: 0.1, upper: 10, log: true}",
                                "{key: \"controllers.ct_pid.kp[0]\", lower: 0.2, upper: 20, log: true}"},
                               {"{key: \"controllers.ct_pid.kd[0]\", lower: 0.1, upper: 10, log: true}",
                                "{key: \"controllers.ct_pid.kd[0]\", lower: 0.3, upper: 12, log: true}"},
                               {"  - {key: \"controllers.ct_pid.kp[1]\", lower: 0.1, upper: 10, log: true}\n", ""},
                               {"  - {key: \"controllers.ct_pid.kd[1]\", lower: 0.1, upper: 10, log: true}\n", ""},
                               {"kp: [3, 3], ki: [0, 0], kd: [3, 3]", "kp: [3, 1], ki: [0, 0], kd: [3, 1.7320508075688772]"},
                               {"algorithm: LN_BOBYQA, max_evaluations: 200, xtol_rel: 1.0e-6",
                                "algorithm: GN_DIRECT_L, max_evaluations: 100, xtol_rel: 0"}});
  TuneRunOptions opt;
  opt.threads = 2;
  const TuneResult r = run_tune(job, opt);
  ASSERT_EQ(r.status, TuneStatus::kOk);
  EXPECT_NEAR(r.best.x(0), 1.0, 1e-2);
  EXPECT_NEAR(r.best.x(1), kSqrt3, 1e-2 * kSqrt3);
  EXPECT_NEAR(r.best.objective, lqr_optimum_value(), 2e-3 * lqr_optimum_value());
}

TEST(TuneSearch, AnActiveTorqueConstraintHoldsAtTheOptimum) {
  // Joint tracking alone wants infinite gains; the motors stop it: the best point must satisfy the
  // torque limit, with the limit nearly reached (the constraint is what ends the improvement).
  const TuneJob job = lqr_job({{"{key: \"controllers.ct_pid.kp[0]\", lower: 0.1, upper: 10, log: true}",
                                "{key: \"controllers.ct_pid.kp[0]\", lower: 1, upper: 1.0e4, log: true}"},
                               {"{key: \"controllers.ct_pid.kd[0]\", lower: 0.1, upper: 10, log: true}",
                                "{key: \"controllers.ct_pid.kd[0]\", lower: 1, upper: 1.0e3, log: true}"},
                               {"  - {key: \"controllers.ct_pid.kp[1]\", lower: 0.1, upper: 10, log: true}\n", ""},
                               {"  - {key: \"controllers.ct_pid.kd[1]\", lower: 0.1, upper: 10, log: true}\n", ""},
                               {"  - {name: push, problem: {initial_state: {q: [0, 0], qdot: [0.1, 0.1]}}}\n", ""},
                               {"q: [0.1, -0.1]", "q: [0.1, 0]"},
                               {"t_end: 20.0", "t_end: 3.0"},
                               {"terms: {ise_joint: 1, ise_joint_rate: 1, ise_joint_accel: 1}", "terms: {ise_joint: 1}"},
                               {"max_evaluations: 200", "max_evaluations: 80"}});
  TuneRunOptions opt;
  opt.threads = 2;
  const TuneResult r = run_tune(job, opt);
  ASSERT_EQ(r.status, TuneStatus::kOk);
  EXPECT_GT(r.infeasible, 0);  // the search did run into the limit
  const auto& c = r.best.scenarios[0].constraints;
  EXPECT_LE(c.at("peak_torque"), kConstraintTolerance);
  EXPECT_GT(c.at("peak_torque"), -0.1) << "the limit is not what stopped the search";
  // Near the bound for this limit: e0^2 / sqrt(kp_max) with kp_max ~ limit / (B11 e0), 9 times lower.
  EXPECT_LT(r.best.objective, 0.2 * r.start_point.objective);
}

TEST(TuneSearch, StartsAreDeterministicInsideTheBoxAndShardsPartitionThem) {
  const TuneJob job = lqr_job({{"max_evaluations: 200", "max_evaluations: 200, starts: 7"}});
  EXPECT_EQ(start_point(job, 0), job.initial_point());
  for (int s = 1; s < 7; ++s) {
    const Vec x = start_point(job, s);
    EXPECT_EQ(x, start_point(job, s));
    EXPECT_NE(x, start_point(job, s == 1 ? 2 : 1));
    for (Eigen::Index i = 0; i < x.size(); ++i) {
      EXPECT_GE(x(i), job.variables[static_cast<size_t>(i)].lower);
      EXPECT_LE(x(i), job.variables[static_cast<size_t>(i)].upper);
    }
  }
  std::multiset<int> all;
  for (int i = 0; i < 3; ++i)
    for (int s : shard_starts(7, i, 3)) all.insert(s);
  EXPECT_EQ(all, (std::multiset<int>{0, 1, 2, 3, 4, 5, 6}));
}

TEST(TuneJournal, EntriesRoundTripExactlyAndATornLastLineIsDropped) {
  const TuneJob job = lqr_job();
  TuneEvaluator ev(job, 2);
  JournalEntry e{0, 3, ev.calibrate()};
  e.eval.x(0) = 0.1 + 0.2;  // not a short decimal
  const JournalEntry back = parse_journal_line(journal_line(e), "test");
  EXPECT_EQ(back.eval.x, e.eval.x);
  EXPECT_EQ(back.eval.value, e.eval.value);
  EXPECT_EQ(back.eval.scenarios[1].terms, e.eval.scenarios[1].terms);
  EXPECT_EQ(back.eval.scenarios[1].constraints, e.eval.scenarios[1].constraints);

  const auto path = flexarm::testing::scratch("journal_test.jsonl");
  const std::string line = journal_line(e);
  {
    std::ofstream out(path);
    out << line << "\n" << line << "\n" << line.substr(0, line.size() / 2);  // killed mid-write
  }
  int torn = 0;
  EXPECT_EQ(read_journal(path.string(), &torn).size(), 2u);
  EXPECT_EQ(torn, 1);
  {
    std::ofstream out(path);
    out << line << "\n{\"start\": 0}\n" << line << "\n";
  }
  try {
    read_journal(path.string());
    ADD_FAILURE() << "accepted";
  } catch (const InputError& err) {
    EXPECT_NE(std::string(err.what()).find("journal_test.jsonl:2"), std::string::npos) << err.what();
  }
  std::filesystem::remove(path);
}

TEST(TuneSearch, ReplayingPartOfTheJournalRetracesTheSameSearch) {
  const TuneJob job = lqr_job({{"max_evaluations: 200, xtol_rel: 1.0e-6", "max_evaluations: 24, xtol_rel: 1.0e-6, starts: 2"}});
  std::vector<JournalEntry> journal;
  TuneRunOptions opt;
  opt.threads = 2;
  opt.on_evaluation = [&](const TuneProgress& p) {
    if (!p.entry->eval.replayed) journal.push_back(*p.entry);
  };
  const TuneResult full = run_tune(job, opt);
  ASSERT_GT(journal.size(), 30u);

  TuneRunOptions resumed;
  resumed.threads = 1;  // and on another number of threads
  resumed.replay.assign(journal.begin(), journal.begin() + 17);  // killed after 17 evaluations
  const TuneResult r = run_tune(job, resumed);
  EXPECT_EQ(r.best.x, full.best.x);
  EXPECT_EQ(r.best.value, full.best.value);
  EXPECT_EQ(r.evaluations, full.evaluations);
  EXPECT_EQ(r.simulated, full.simulated - 17);
  ASSERT_EQ(r.starts.size(), 2u);
  EXPECT_EQ(r.starts[1].values, full.starts[1].values);

  TuneRunOptions merge;
  merge.replay_only = true;
  merge.replay = resumed.replay;
  EXPECT_THROW(run_tune(job, merge), InputError);  // a merge never simulates what is missing
  merge.replay = journal;
  const TuneResult m = run_tune(job, merge);
  EXPECT_EQ(m.simulated, 0);
  EXPECT_EQ(m.best.x, full.best.x);
}

}  // namespace
}  // namespace flexarm

namespace flexarm {
namespace {

// The linearised-loop constraint of a controller behind a Kalman filter: the loop with the filter as its
// compensator (Controller::linear_compensator), whose spectral radius is the larger of the regulator's
// and the filter's (the separation principle) — not that of a static map by differences.
TEST(TuneJob, TheStabilityConstraintOfAControllerBehindAKalmanFilterIsTheLqgLoops) {
  std::string text = read(kTuneDir + "/paper_lqr.yaml");
  text = replaced(text, "problem: ../paper.yaml", "problem: ../paper_sensors.yaml");
  EXPECT_NO_THROW((void)load_tune_job_text(text, "paper_lqr.yaml", kTuneDir));
  const Problem p = load_problem(std::string(FLEXARM_SOURCE_DIR) + "/problems/paper_sensors.yaml");
  const ArmModel model(p.plant);
  const auto c = make_controller("lqr", p, model);
  const auto& lqr = dynamic_cast<const ModalLqr&>(*c);
  const Mat& Ad = lqr.design().sampled.Ad;
  const Mat I_LC = Mat::Identity(Ad.rows(), Ad.cols()) - lqr.estimator().gain() * lqr.estimator().sensors().C;
  const double separated = std::max((Ad - lqr.design().sampled.Bd * lqr.design().K).eigenvalues().cwiseAbs().maxCoeff(),
                                    (I_LC * Ad).eigenvalues().cwiseAbs().maxCoeff());
  const double radius = closed_loop_spectral_radius(model, simulation_setup(p, model), *c);
  EXPECT_NEAR(radius, separated, 1e-10);
  EXPECT_LT(radius, 1.0);
}

}  // namespace
}  // namespace flexarm
