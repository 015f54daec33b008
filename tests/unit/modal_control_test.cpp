// The modal state feedback: the hold-integrated cost against quadrature, the arm's DARE against Newton,
// Q-learning on the 12-state linear arm against Hewer and the DARE, the sensors' observability, the
// Kalman filter + instrumental-variable identification on the linear arm at 1 % noise, rl_modal on the
// nonlinear paper scenario, and the bad inputs refused before any simulation.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <random>

#include <unsupported/Eigen/MatrixFunctions>

#include "flexarm/control/arm_lqr.hpp"
#include "flexarm/control/modal_lqr.hpp"
#include "flexarm/control/modal_rl.hpp"
#include "flexarm/control/sensors.hpp"
#include "flexarm/control/state_estimator.hpp"
#include "flexarm/core/error.hpp"
#include "flexarm/schema/problem.hpp"
#include "flexarm/schema/problem_setup.hpp"
#include "flexarm/learning/learn_job.hpp"
#include "flexarm/learning/learners.hpp"
#include "flexarm/learning/policy_iteration.hpp"
#include "flexarm/learning/transition_fit.hpp"
#include "flexarm/simulation/simulator.hpp"

namespace flexarm {
namespace {

const std::string kSource = FLEXARM_SOURCE_DIR;

/// The paper problem with rl_modal's K0 the joint PD (the gain far from the optimum the tests start from).
Problem paper_with_pd_start() {
  Problem p = load_problem(kSource + "/problems/paper.yaml");
  p.controllers.rl_modal.K0 = "pd";
  return p;
}

struct PaperArm {
  Problem p = paper_with_pd_start();
  ArmModel model{p.plant};
  LqrWeights w = lqr_weights(p, model);
  Vec q_lin = linearization_point(p, model);
  double T = p.simulation.control_period;
};

double rel(const Mat& a, const Mat& b) { return (a - b).norm() / b.norm(); }

TEST(ModalLqr, HoldIntegratedCostEqualsQuadratureOfTheSampledTrajectory) {
  PaperArm a;
  const ArmLqr d = sample_arm(a.model, a.model.nominal_inertia(), a.q_lin, a.w, a.T);
  const int n = static_cast<int>(d.A.rows());
  // x(s) = e^{As} x0 + (int_0^s e^{At} dt) B u = Phi(s) [x0; u]; cost = int Phi^T Q Phi + [0 I]^T R [0 I].
  // Composite Simpson with 400 intervals on [0, T] (error ~ (w T)^4 / N^4: far below 1e-10).
  const int N = 400;
  Mat W = Mat::Zero(n + 2, n + 2);
  for (int k = 0; k <= N; ++k) {
    const double s = a.T * k / N;
    Mat Z = Mat::Zero(n + 2, n + 2);
    Z.topLeftCorner(n, n) = d.A * s;
    Z.topRightCorner(n, 2) = d.B * s;
    const Mat E = Z.exp();
    const Mat Phi = E.topRows(n);
    Mat Ipart = Mat::Zero(2, n + 2);
    Ipart.rightCols(2) = Mat::Identity(2, 2);
    const double wk = (k == 0 || k == N) ? 1.0 : (k % 2 ? 4.0 : 2.0);
    W += wk * (Phi.transpose() * a.w.Q * Phi + Ipart.transpose() * a.w.R * Ipart);
  }
  W *= a.T / (3.0 * N);
  Mat Wd(n + 2, n + 2);
  Wd << d.sampled.Qd, d.sampled.Sd, d.sampled.Sd.transpose(), d.sampled.Rd;
  EXPECT_LT(rel(Wd, W), 1e-10) << "Van Loan vs Simpson";
  // And the rectangle rule it replaces is off by the hold's dynamics (the cross term is not zero).
  EXPECT_GT(d.sampled.Sd.norm(), 1e-6 * d.sampled.Rd.norm());
}

TEST(ModalLqr, ArmDareAgreesWithNewtonFromTheJointPdAndStabilises) {
  PaperArm a;
  const ArmLqr d = design_arm_lqr(a.model, a.model.nominal_inertia(), a.q_lin, a.w, a.T);
  ASSERT_TRUE(d.ok()) << d.message;
  EXPECT_LT(d.spectral_radius, 1.0);
  RiccatiProblem rp;
  rp.domain = TimeDomain::kDiscrete;
  rp.A = d.sampled.Ad;
  rp.B = d.sampled.Bd;
  rp.Q = d.sampled.Qd;
  rp.R = d.sampled.Rd;
  rp.S = d.sampled.Sd;
  const auto its = newton_iterates(rp, rl_modal_initial_gain(a.p, a.model), 60);
  ASSERT_FALSE(its.empty());
  EXPECT_LT(scaled_gain_error(its.back().K, d.K, a.w), 1e-8);
  EXPECT_LT(scaled_value_error(its.back().X, d.P, a.w), 1e-8);
}

/// `flexarm learn`'s job on the 12-state sampled arm as a user gives it — raw coordinates (the LQR's
/// vibration weights, the sampled cost), K0 the hold-integrated LQR, every learn setting at its default:
/// the job chooses the learner's coordinates (Bryson's scales read back from Q and R) and the batch
/// size itself, and reaches the DARE to 1e-8 (in raw coordinates it stopped at 5.8e-8 / 1.8e-6).
TEST(ModalLqr, LearnJobReachesTheDareOfThe12StateArmByItself) {
  PaperArm a;
  const ArmLqr d = design_arm_lqr(a.model, a.model.nominal_inertia(), a.q_lin, a.w, a.T, false);
  const ArmLqr k0 = design_arm_lqr(a.model, a.model.nominal_inertia(), a.q_lin, a.w, a.T, true);
  ASSERT_TRUE(d.ok() && k0.ok());
  LearnProblem lp;
  lp.plant.domain = TimeDomain::kDiscrete;
  lp.plant.A = d.sampled.Ad;
  lp.plant.B = d.sampled.Bd;
  lp.plant.Q = d.sampled.Qd;
  lp.plant.R = d.sampled.Rd;
  lp.K0 = k0.K;
  lp.algorithms = {LearnAlgorithm::kQLearning};
  const LearnJob job = run_learning(lp);
  ASSERT_EQ(job.reports.size(), 1u);
  const LearnReport& r = job.reports[0];
  EXPECT_TRUE(r.ok) << r.verdict;
  EXPECT_LT(r.rel_err_P, 1e-8) << r.verdict;
  EXPECT_LT(r.rel_err_K, 1e-8) << r.verdict;
  ASSERT_EQ(r.x_scale.size(), 12);
  // The scales it chose are Bryson's of the design (Q = sum c c^T / o^2 T: x_scale sqrt(Q_ii) constant).
  for (int i = 0; i < 12; ++i) EXPECT_NEAR(r.x_scale(i) / a.w.x_scale(i), r.x_scale(0) / a.w.x_scale(0), 1e-9) << i;
  // Each iterate is mapped back to the problem's coordinates: the learned K stabilises the plant.
  EXPECT_TRUE(r.checks.back().stabilizing);
}

TEST(ModalLqr, QLearningOnTheLinear12StateArmReachesTheDareAndEveryIterateIsHewers) {
  PaperArm a;
  const ArmLqr d = design_arm_lqr(a.model, a.model.nominal_inertia(), a.q_lin, a.w, a.T, false);
  ASSERT_TRUE(d.ok());
  ASSERT_EQ(d.sampled.Ad.rows(), 12);
  // Scaled coordinates x~ = x / x_scale, u~ = u / u_scale (the learner's), exact data: 2000 transitions
  // under the joint PD with Gaussian exploration from random states.
  const Vec& xs = a.w.x_scale;
  const Vec& us = a.w.u_scale;
  const Mat A = xs.cwiseInverse().asDiagonal() * d.sampled.Ad * xs.asDiagonal();
  const Mat B = xs.cwiseInverse().asDiagonal() * d.sampled.Bd * us.asDiagonal();
  const Mat Qd = xs.asDiagonal() * d.sampled.Qd * xs.asDiagonal();
  const Mat Rd = us.asDiagonal() * d.sampled.Rd * us.asDiagonal();
  const Mat K0 = us.cwiseInverse().asDiagonal() * rl_modal_initial_gain(a.p, a.model) * xs.asDiagonal();
  const int N = 2000;
  std::mt19937_64 rng(7);
  std::normal_distribution<double> g(0.0, 1.0);
  Mat X(12, N), U(2, N), Xn(12, N);
  for (int k = 0; k < N; ++k) {
    Vec x(12), e(2);
    for (int i = 0; i < 12; ++i) x(i) = g(rng);
    for (int i = 0; i < 2; ++i) e(i) = g(rng);
    X.col(k) = x;
    U.col(k) = -K0 * x + e;
    Xn.col(k) = A * x + B * U.col(k);
  }
  LearnSettings s;
  s.max_iterations = 10;
  s.tol = 1e-12;
  s.rank_tol = 1e-13;
  const LearnTrace tr = learn_q_batch(X, U, Xn, Qd, Rd, 1.0, K0, s);
  ASSERT_FALSE(tr.iterates.empty()) << tr.status_text();
  const auto hewer = hewer_iterates(A, B, Qd, Rd, K0, 1.0, static_cast<int>(tr.iterates.size()));
  ASSERT_EQ(hewer.size(), tr.iterates.size());
  for (size_t l = 0; l < hewer.size(); ++l) {
    EXPECT_LT(rel(tr.iterates[l].K, hewer[l].K), 1e-8) << "iterate " << l + 1;
    EXPECT_LT(rel(tr.iterates[l].P, hewer[l].P), 1e-8) << "iterate " << l + 1;
  }
  const Mat Ks = us.cwiseInverse().asDiagonal() * d.K * xs.asDiagonal();
  const Mat Ps = xs.asDiagonal() * d.P * xs.asDiagonal();
  EXPECT_LT(rel(tr.iterates.back().K, Ks), 1e-8) << tr.iterates.size() << " iterations";
  // P_l is the value of K_{l-1}: compare the value of the final gain.
  const auto Pfinal = evaluate_policy(A, B, Qd, Rd, tr.iterates.back().K, 1.0);
  ASSERT_TRUE(Pfinal.has_value());
  EXPECT_LT(rel(*Pfinal, Ps), 1e-8);
  EXPECT_LE(tr.iterates.size(), 10u);
}

TEST(ModalSensors, StrainRowIsTheRootCurvatureAndAnUnobservableSetIsNamed) {
  PaperArm a;
  const ArmLqr d = sample_arm(a.model, a.model.nominal_inertia(), a.q_lin, a.w, a.T);
  SensorSpec s;
  const SensorModel m = make_sensor_model(a.model, s);
  ASSERT_EQ(m.names, (std::vector<std::string>{"encoder1", "encoder2", "strain1", "strain2"}));
  EXPECT_EQ(m.C(2, a.model.delta_index(0, 1)), a.model.modes(0).ddphi_root(1));
  EXPECT_EQ(m.C(3, a.model.delta_index(1, 0)), a.model.modes(1).ddphi_root(0));
  EXPECT_EQ(unobservable_mode(a.model, d.sampled.Ad, m, a.w.x_scale, a.T), "");
  // Strain gauges alone cannot see where the joints are: the rigid-body motion is unobservable.
  s.encoders = false;
  const std::string why = unobservable_mode(a.model, d.sampled.Ad, make_sensor_model(a.model, s), a.w.x_scale, a.T);
  EXPECT_NE(why.find("rigid-body mode"), std::string::npos) << why;
  EXPECT_NE(why.find("theta"), std::string::npos) << why;
}

/// The linear 12-state arm under the joint PD plus probing (10 % of the torque limits), encoders + root
/// strain with noise 1 % of each signal's RMS, 20 s at 1 ms: the Kalman filter's estimate, the fit
/// with model instruments (and, for the record, least squares on the estimates), the DARE of the fit.
TEST(ModalSensors, KalmanFilterAndIdentifyThenDareAt1PercentNoiseOnTheLinearArm) {
  PaperArm a;
  const ArmLqr d = design_arm_lqr(a.model, a.model.nominal_inertia(), a.q_lin, a.w, a.T, false);
  ASSERT_TRUE(d.ok());
  const Mat& Ad = d.sampled.Ad;
  const Mat& Bd = d.sampled.Bd;
  const int nx = static_cast<int>(Ad.rows());
  const Mat Kb = rl_modal_initial_gain(a.p, a.model);
  const Vec2 probing = 0.1 * Vec2(a.model.params().actuators.torque_limit(0), a.model.params().actuators.torque_limit(1));
  const int N = 20000;
  std::mt19937_64 rng(3);
  std::normal_distribution<double> g(0.0, 1.0);
  std::vector<Vec2> n(N);
  for (auto& v : n) v = Vec2(probing(0) * g(rng), probing(1) * g(rng));
  // Noise levels: 1 % of the RMS of each sensor's noise-free signal (the larger of each pair).
  SensorSpec spec;
  const SensorModel sm = make_sensor_model(a.model, spec);
  Vec ms = Vec::Zero(sm.size()), x = Vec::Zero(nx);
  for (int k = 0; k < N; ++k) {
    ms += (sm.C * x).cwiseAbs2();
    x = Ad * x + Bd * (-Kb * x + n[k]);
  }
  ms = (ms / N).cwiseSqrt();
  spec.encoder_noise = 0.01 * std::max(ms(0), ms(1));
  spec.strain_noise = 0.01 * std::max(ms(2), ms(3));
  StateEstimator est(a.model, spec, Ad, Bd, Vec::Zero(nx), a.w.x_scale, Vec2(1e9, 1e9), a.T, 11);
  TransitionSums iv, ls;
  iv.resize(nx, 2);
  ls.resize(nx, 2);
  x.setZero();
  Vec aux = Vec::Zero(nx), xh_prev, u_prev, aux_prev, aux_u_prev;
  for (int k = 0; k < N; ++k) {
    const Vec xh = est.update(x);
    const Vec2 u = -Kb * xh + n[k];
    const Vec2 aux_u = -Kb * aux + n[k];
    if (k > 0) {
      Vec z(nx + 3), zeta(nx + 3);
      z << xh_prev, u_prev, 1.0;
      zeta << aux_prev, aux_u_prev, 1.0;
      iv.add(z, zeta, xh);
      ls.add(z, z, xh);
    }
    est.predict(u);
    xh_prev = xh;
    u_prev = u;
    aux_prev = aux;
    aux_u_prev = aux_u;
    x = Ad * x + Bd * u;
    aux = Ad * aux + Bd * aux_u;
  }
  const Mat Sigma = a.w.x_scale.cwiseAbs2().asDiagonal();
  const double Jstar = (d.P * Sigma).trace();
  auto judge = [&](const TransitionSums& s, double& kerr, double& gap) {
    const TransitionFit f = fit_transitions(s, nx, 2);
    ASSERT_TRUE(f.ok) << f.reason;
    SampledLqr m = d.sampled;
    m.Ad = f.Ad;
    m.Bd = f.Bd;
    const RiccatiResult r = solve_sampled_lqr(m);
    ASSERT_TRUE(r.ok()) << r.message;
    kerr = scaled_gain_error(r.K, d.K, a.w);
    const auto J = gain_cost(d.sampled, r.K, Sigma);
    ASSERT_TRUE(J.has_value()) << "the identified gain does not stabilise the arm";
    gap = *J / Jstar - 1.0;
  };
  double kerr_iv = 0, gap_iv = 0, kerr_ls = 0, gap_ls = 0;
  judge(iv, kerr_iv, gap_iv);
  judge(ls, kerr_ls, gap_ls);
  RecordProperty("K_err_scaled_model_instruments", std::to_string(kerr_iv));
  RecordProperty("cost_gap_model_instruments", std::to_string(gap_iv));
  RecordProperty("K_err_scaled_least_squares", std::to_string(kerr_ls));
  RecordProperty("cost_gap_least_squares", std::to_string(gap_ls));
  std::printf("1 %% noise, 20 s: model instruments K err %.3g (scaled), J/J*-1 %.3g; least squares %.3g, %.3g\n",
              kerr_iv, gap_iv, kerr_ls, gap_ls);
  EXPECT_LT(kerr_iv, 0.03);
  EXPECT_LT(gap_iv, 1e-3);
}

/// rl_modal on the nonlinear paper scenario, true state, no noise: within 1 % (scaled) of the optimum of
/// the current payload before each payload step and at the end, and never a gain that destabilises the
/// physics linearisation switched in.
Problem with(const std::string& edit_from, const std::string& edit_to, const std::string& file = "paper.yaml");

/// The accepted proposals of an rl_modal run, each checked to keep the physics' loop stable.
int accepted_and_stabilising(const Table& u) {
  const int acc = u.column("accepted"), rho = u.column("rho_physics");
  int accepted = 0;
  for (const auto& row : u.rows) {
    if (row[static_cast<size_t>(acc)] < 0.5) continue;
    ++accepted;
    EXPECT_LT(row[static_cast<size_t>(rho)], 1.0) << "accepted a destabilising gain at t = " << row[0];
  }
  return accepted;
}

/// rl_modal's run on a problem: the log's t and rl_k_err, within 1 % of K* at the end of every payload
/// segment and never a destabilising gain (with more than three accepted).
struct ModalRun {
  std::vector<double> t, err;
};
ModalRun run_rl_modal_and_check_segments(const Problem& p) {
  const ArmModel model(p.plant);
  auto c = make_controller("rl_modal", p, model);
  const SimulationResult r = simulate(model, simulation_setup(p, model), *c);
  EXPECT_TRUE(r.ok()) << r.message;
  ModalRun run{r.log.values("t"), r.log.values("rl_k_err")};
  EXPECT_FALSE(run.err.empty());
  for (double probe : {14.99, 34.99, 49.99}) {
    size_t k = 0;
    while (k + 1 < run.t.size() && run.t[k + 1] <= probe) ++k;
    if (k < run.err.size()) {
      EXPECT_LT(run.err[k], 0.01) << "at t = " << run.t[k];
    }
  }
  EXPECT_GT(accepted_and_stabilising(dynamic_cast<const ModalRL&>(*c).updates()), 3);
  return run;
}

TEST(ModalRl, LearnsTheArmsDareOnTheNonlinearPaperScenarioAtBothPayloads) {
  // From the joint PD (98 % from K* in the scaled norm), not from the LQR the main job starts from.
  const Problem p = with("K0: lqr", "K0: pd");
  ASSERT_EQ(p.controllers.rl_modal.state, "true");
  run_rl_modal_and_check_segments(p);
}

/// The actor-critic (critic: the Q-function of the gain in force by least-squares TD on the window's model
/// predictions; actor: Gauss-Newton steps) on the same scenario: within 1e-3 (scaled) of K* in the first
/// segment, where the arm stays within 7 deg of the rest configuration K* is designed at (the local
/// optimum moves 1.4e-3 from it at 10 deg: docs/LEARNING.md), within 1 % at the end of every segment,
/// never a destabilising gain.
TEST(ModalRl, ActorCriticConvergesToTheArmsDareOnTheNonlinearPaperScenario) {
  const Problem p = with("rl_modal: {learner: identify_dare", "rl_modal: {learner: actor_critic");
  ASSERT_EQ(p.controllers.rl_modal.learner, "actor_critic");
  const ModalRun run = run_rl_modal_and_check_segments(p);
  double best = INFINITY;
  for (size_t k = 0; k < run.t.size() && k < run.err.size(); ++k)
    if (run.t[k] >= 3.0 && run.t[k] < 15.0) best = std::min(best, run.err[k]);
  EXPECT_LT(best, 1e-3);
}

TEST(ModalBadInput, TheActorCriticsKeysAreCheckedWhereTheyAreRead) {
  const std::string line = "rl_modal: {learner: identify_dare,";
  for (const auto& [edit, key] : std::vector<std::pair<std::string, std::string>>{
           {"rl_modal: {learner: actor_critic, actor_step: 1.5,", "actor_step"},
           {"rl_modal: {learner: actor_critic, critic_targets: replay,", "critic_targets"},
           {"rl_modal: {learner: actor_critic, critic: cubic,", "critic"},
           {"rl_modal: {learner: actor_critic, critic_horizon: 1000,", "critic_horizon"},
           {"rl_modal: {learner: actor_critics,", "learner"}}) {
    std::string msg;
    try {
      with(line, edit);
    } catch (const InputError& e) {
      msg = e.what();
    }
    EXPECT_NE(msg.find("controllers.rl_modal." + key), std::string::npos) << edit << ": " << msg;
  }
}

Problem with(const std::string& edit_from, const std::string& edit_to, const std::string& file) {
  std::string text;
  {
    std::ifstream f(kSource + "/problems/" + file);
    text.assign(std::istreambuf_iterator<char>(f), {});
  }
  const auto at = text.find(edit_from);
  EXPECT_NE(at, std::string::npos) << edit_from;
  text.replace(at, edit_from.size(), edit_to);
  return load_problem_text(text, "edited.yaml");
}

std::string refusal(const Problem& p, const std::string& controller) {
  const ArmModel model(p.plant);
  try {
    make_controller(controller, p, model);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(ModalBadInput, EachIsRefusedBeforeAnySimulationWithTheKeyNamed) {
  const std::string lqr = "  lqr: {weights: vibration, scales: {joint_angle_deg: 0.5, tip_deflection: 2.0e-5, tip_rate: 0.002}}";
  // Q zero: the marginally stable modes are not detectable through it, no stabilising solution.
  std::string zeros = "[";
  for (int i = 0; i < 12; ++i) zeros += std::string(i ? ", " : "") + "0";
  zeros += "]";
  auto msg = refusal(with(lqr, "  lqr: {weights: matrices, Q: " + zeros + ", R: [1, 1]}"), "lqr");
  EXPECT_NE(msg.find("controllers.lqr"), std::string::npos) << msg;
  EXPECT_NE(msg.find("no stabilising solution"), std::string::npos) << msg;
  // Q not PSD, R not PD: the reader.
  EXPECT_THROW(with(lqr, "  lqr: {weights: matrices, Q: [1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, -1], R: [1, 1]}"), InputError);
  EXPECT_THROW(with(lqr, "  lqr: {weights: matrices, Q: [1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1], R: [1, 0]}"), InputError);
  // Strain gauges only: the joints' rigid-body motion is unobservable.
  msg = refusal(with("sensors: {estimator: kalman, encoders: {noise: 4.43e-4}, strain: {noise: 1.0e-3}}",
                     "sensors: {estimator: kalman, strain: {noise: 1.0e-3}}", "paper_sensors.yaml"),
                "lqr");
  EXPECT_NE(msg.find("not observable"), std::string::npos) << msg;
  EXPECT_NE(msg.find("rigid-body"), std::string::npos) << msg;
  // An initial gain beyond joint 2's sampled-data limit.
  Problem fast_pd = with("pd: {kp: [8.0, 0.5], kd: [3.0, 0.2]}", "pd: {kp: [8.0, 0.5], kd: [3.0, 2.0]}", "paper_sensors.yaml");
  fast_pd.controllers.rl_modal.K0 = "pd";
  msg = refusal(fast_pd, "rl_modal");
  EXPECT_NE(msg.find("controllers.rl_modal.K0"), std::string::npos) << msg;
  EXPECT_NE(msg.find("does not stabilise"), std::string::npos) << msg;
  // The payload learner estimates from the sensors; its range and probe are checked where they are read.
  const std::string rl_modal_line = "K0: lqr, state: estimate}";
  msg = "";
  try {
    with(rl_modal_line, "K0: lqr, state: true}", "paper_sensors.yaml");
  } catch (const InputError& e) {
    msg = e.what();
  }
  EXPECT_NE(msg.find("controllers.rl_modal.learner"), std::string::npos) << msg;
  EXPECT_NE(msg.find("state: estimate"), std::string::npos) << msg;
  for (const char* bad : {"K0: lqr, state: estimate, payload_range: [0.5, 0.2]}",
                          "K0: lqr, state: estimate, payload_range: [0, 1.0e5]}",
                          "K0: lqr, state: estimate, probing_frequency_hz: 500}",
                          "K0: lqr, state: estimate, probing_cutoff_hz: 10}",
                          "K0: lqr, state: estimate, probing_weights: [0, 0]}"})
    EXPECT_THROW(with(rl_modal_line, bad, "paper_sensors.yaml"), InputError) << bad;
  // A window shorter than two updates cannot be split.
  EXPECT_THROW(with("window: 3.0, update_period: 0.5", "window: 0.5, update_period: 0.5"), InputError);
}

/// LQG is not robust by construction: with these weights the filter at the nominal payload
/// destabilises the 38 Hz mode once the 0.2 kg load is picked up (the state feedback alone stays stable).
/// The design-time check across the payload schedule says so; the shipped weights pass it.
TEST(ModalLqr, PayloadScheduleCheckFindsTheLqgLoopThatThePickUpDestabilises) {
  const std::string lqr = "  lqr: {weights: vibration, scales: {joint_angle_deg: 0.5, tip_deflection: 2.0e-5, tip_rate: 0.002}}";
  auto check = [](const Problem& p) {
    const ArmModel model(p.plant);
    auto c = make_controller("lqr", p, model);
    return dynamic_cast<const ModalLqr&>(*c).payload_stability;
  };
  const auto bad = check(with(lqr, "  lqr: {weights: vibration, scales: {tip_deflection: 2.0e-5, joint_angle_deg: 1.0, joint_rate: 0.05}}",
                              "paper_sensors.yaml"));
  ASSERT_EQ(bad.size(), 2u);
  EXPECT_LT(bad[0].radius, 1.0);
  EXPECT_NEAR(bad[1].mass, 0.357, 1e-12);
  EXPECT_GT(bad[1].radius, 1.0);
  for (const auto& s : check(load_problem(kSource + "/problems/paper_sensors.yaml"))) EXPECT_LT(s.radius, 1.0) << s.mass;
  for (const auto& s : check(load_problem(kSource + "/problems/paper.yaml"))) EXPECT_LT(s.radius, 1.0) << s.mass;
}

/// From encoders and strain gauges (problems/paper_sensors.yaml): whatever the learner proposes, no gain
/// that destabilises the physics' LQG loop is switched in.
TEST(ModalRl, WithTheKalmanFilterNoDestabilisingGainIsSwitchedIn) {
  const Problem p = load_problem(kSource + "/problems/paper_sensors.yaml");
  const ArmModel model(p.plant);
  auto c = make_controller("rl_modal", p, model);
  const SimulationResult r = simulate(model, simulation_setup(p, model), *c);
  ASSERT_TRUE(r.ok()) << r.message;
  const Table& u = dynamic_cast<const ModalRL&>(*c).updates();
  EXPECT_GE(accepted_and_stabilising(u), 1);
  EXPECT_GT(u.rows.size(), 80u);
}

TEST(ModalBadInput, ResolvedProblemWithTheModalKeysReloadsTheSame) {
  const Problem p = load_problem(kSource + "/problems/paper.yaml");
  const Problem q = load_problem_text(to_yaml(p), "resolved");
  EXPECT_EQ(to_yaml(q).substr(to_yaml(q).find("\nname:")), to_yaml(p).substr(to_yaml(p).find("\nname:")));
  EXPECT_TRUE(q.controllers.defines("lqr") && q.controllers.defines("rl_modal"));
  EXPECT_EQ(q.sensors.strain_noise, p.sensors.strain_noise);
}

}  // namespace
}  // namespace flexarm
