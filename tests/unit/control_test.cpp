// The paper's three controllers: designed error dynamics on an exactly known rigid plant, Lyapunov
// decrease of the adaptive law under payload mismatch, convergence of the RL loop to the sampled LQR
// gain, and the inverse kinematics of the tip trajectory.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>

#include "flexarm/control/actor_critic.hpp"
#include "flexarm/control/computed_torque.hpp"
#include "flexarm/control/slotine_li.hpp"
#include "flexarm/schema/problem.hpp"
#include "flexarm/learning/policy_iteration.hpp"
#include "flexarm/simulation/metrics.hpp"
#include "flexarm/simulation/simulator.hpp"

#include "test_support.hpp"

namespace flexarm {
namespace {

const std::string kSource = FLEXARM_SOURCE_DIR;

ArmParams paper_plant(int modes) {
  ArmParams p = load_problem(kSource + "/problems/paper.yaml").plant;
  p.links[0].modes = p.links[1].modes = modes;
  return p;
}

SimulationSetup setup_for(const ArmModel& model, double t_end, double hold) {
  SimulationSetup s;
  s.options.t_end = t_end;
  s.options.control_period = hold;
  s.options.output_period = 0.01;
  s.options.saturate = false;
  s.payload = PayloadSchedule(model.params().payload, {});
  s.x0 = Vec::Zero(model.nx());
  return s;
}

TEST(ComputedTorque, RigidPlantFollowsTheDesignedErrorDynamics) {
  // Rigid links, exact model, zero reference, initial error e0: e'' + kd e' + kp e = 0 with a double
  // pole at -5 (kp = 25, kd = 10): e(t) = e0 (1 + 5 t) exp(-5 t). The hold of 0.1 ms adds O(h) error.
  const ArmModel model(paper_plant(0));
  auto s = setup_for(model, 2.0, 1e-4);
  auto ref = std::make_shared<SineTrajectory>();
  ref->amplitude_deg = {0.0, 0.0};
  s.trajectory = ref;
  const Vec2 e0(0.05, -0.03);
  s.x0.head(2) = -e0;  // e = 0 - theta
  ComputedTorquePID ct(model, Vec2(25, 25), Vec2(0, 0), Vec2(10, 10));
  const auto res = simulate(model, s, ct);
  ASSERT_TRUE(res.ok()) << res.message;
  const auto t = res.log.values("t"), e1 = res.log.values("e1"), e2 = res.log.values("e2");
  double worst = 0.0;
  for (size_t i = 0; i < t.size(); ++i) {
    const double shape = (1 + 5 * t[i]) * std::exp(-5 * t[i]);
    worst = std::max({worst, std::abs(e1[i] - e0(0) * shape), std::abs(e2[i] - e0(1) * shape)});
  }
  EXPECT_LT(worst, 1e-3 * e0.norm());
  EXPECT_GT(std::abs(e1[10]), 0.5 * std::abs(e0(0)) * (1 + 0.5) * std::exp(-0.5));  // it did move as designed
}

TEST(ComputedTorque, TrackingErrorOnTheFlexibleNominalPlantIsAHoldArtefact) {
  // With the deflection accelerations eliminated the inversion is exact in continuous time (the model
  // test checks thetadd = a to round-off), so the tracking error on the nominal flexible plant comes
  // from the zero-order hold and must shrink when the hold does.
  const ArmModel model(paper_plant(2));
  auto err = [&](double hold) {
    auto s = setup_for(model, 3.0, hold);
    s.trajectory = std::make_shared<SineTrajectory>();  // 10 deg sin(0.05 t), the paper's
    // start on the reference, so that the continuous-time error is identically zero
    s.x0(model.nq()) = s.trajectory->at(0.0).vel(0);
    s.x0(model.nq() + 1) = s.trajectory->at(0.0).vel(1);
    ComputedTorquePID ct(model, Vec2(100, 100), Vec2(0, 0), Vec2(100, 100));
    const auto res = simulate(model, s, ct);
    EXPECT_TRUE(res.ok()) << res.message;
    double m = 0.0;
    for (double v : res.log.values("e2")) m = std::max(m, std::abs(v));
    return m;
  };
  const double e_1ms = err(1e-3), e_quarter = err(2.5e-4);
  EXPECT_LT(e_1ms, 1e-3);
  EXPECT_GT(e_1ms / e_quarter, 2.0);
}

TEST(SlotineLi, RegressorIsExactlyThePayloadSensitivityOfTheRigidModel) {
  const ArmModel model(paper_plant(2));
  SlotineLiAdaptive ad(model, Vec2(1, 1), Vec2(50, 50), Vec2(1, 1));
  Vec q = Vec::Zero(model.nq()), qd = Vec::Zero(model.nq());
  q(1) = 0.4;
  qd(0) = 0.3;
  qd(1) = -0.2;
  const Vec2 qdr(0.25, -0.1), qddr(0.5, 0.7);
  Mat2 Y;
  Vec2 known;
  ad.regressor(q, qd, qdr, qddr, Y, known);
  const PayloadParams pay{0.357, 0.002};
  const auto terms = model.inertia_terms(pay);
  Mat B, C;
  mass_matrix(terms, q, B);
  coriolis_matrix(terms, q, qd, C);
  const Vec2 direct = B.topLeftCorner(2, 2) * qddr + C.topLeftCorner(2, 2) * qdr;
  FLEXARM_EXPECT_MATRIX_NEAR(known + Y * Vec2(pay.mass, pay.inertia), direct, 1e-13 * direct.norm());
}

TEST(SlotineLi, LyapunovFunctionDoesNotIncreaseUnderPayloadMismatch) {
  // Rigid plant carrying 0.357 kg while the controller starts from the nominal 0.157 kg:
  // V = 1/2 s^T B s + 1/2 (m_hat - m)^2 / gamma is non-increasing (V' = -s^T K_D s) up to the hold.
  const ArmModel model(paper_plant(0));
  auto s = setup_for(model, 5.0, 1e-4);
  s.options.output_period = 0.001;
  s.payload = PayloadSchedule(model.params().payload, {{0.0, PayloadParams{0.357, 0.0}}});
  s.trajectory = std::make_shared<SineTrajectory>([] {
    SineTrajectory t;
    t.omega = {1.0, 1.5};
    return t;
  }());
  const double gamma = 5.0;
  SlotineLiAdaptive ad(model, Vec2(1, 1), Vec2(20, 20), Vec2(gamma, 0.0));
  const auto res = simulate(model, s, ad);
  ASSERT_TRUE(res.ok()) << res.message;
  const auto th2 = res.log.values("theta2"), s1 = res.log.values("s1"), s2 = res.log.values("s2");
  const auto mh = res.log.values("mass_hat");
  const auto terms = model.inertia_terms({0.357, 0.0});
  std::vector<double> V;
  for (size_t i = 0; i < th2.size(); ++i) {
    Vec q = Vec::Zero(model.nq());
    q(1) = th2[i];
    Mat B;
    mass_matrix(terms, q, B);
    const Vec2 sv(s1[i], s2[i]);
    V.push_back(0.5 * sv.dot(B.topLeftCorner(2, 2) * sv) + 0.5 * std::pow(mh[i] - 0.357, 2) / gamma);
  }
  double worst_rise = 0.0;
  for (size_t i = 1; i < V.size(); ++i) worst_rise = std::max(worst_rise, V[i] - V[i - 1]);
  EXPECT_LE(worst_rise, 1e-4 * V.front());
  EXPECT_LT(V.back(), 0.5 * V.front());
  EXPECT_NE(mh.back(), mh.front());  // the estimate adapted
}

TEST(ActorCritic, OnARigidPlantPolicyIterationReachesTheSampledLqrGain) {
  // Exact linearisation (rigid links) + probing: the data-based critic sees the sampled double
  // integrator, so the gain must converge to the Hewer limit = the DARE solution of that problem.
  const ArmModel model(paper_plant(0));
  auto s = setup_for(model, 12.0, 1e-3);
  s.trajectory = std::make_shared<SineTrajectory>();
  ActorCriticOptions o;
  o.period = 0.01;
  o.window = 100;
  o.probing_std = 0.5;
  o.K0 = Mat::Zero(2, 4);
  o.K0(0, 0) = o.K0(1, 1) = 4.5;
  o.K0(0, 2) = o.K0(1, 3) = 5.5;
  ActorCriticRL rl(model, o, 1e-3);
  const auto res = simulate(model, s, rl);
  ASSERT_TRUE(res.ok()) << res.message;
  const auto it = hewer_iterates(rl.A(), rl.B(), 0.01 * Mat::Identity(4, 4), 0.01 * Mat::Identity(2, 2), o.K0, 1.0, 40);
  const Mat& Kstar = it.back().K;
  EXPECT_NEAR(Kstar(0, 0), 1.0, 0.02);  // continuous-time LQR: Kp = 1, Kd = sqrt(3)
  EXPECT_NEAR(Kstar(0, 2), std::sqrt(3.0), 0.02);
  FLEXARM_EXPECT_MATRIX_NEAR(rl.gain(), Kstar, 5e-3 * Kstar.norm());
  EXPECT_FALSE(rl.learning());  // it converged and stopped probing
  ASSERT_FALSE(rl.updates().rows.empty());
  EXPECT_LE(rl.updates().rows.size(), 12u);
}

TipSineTrajectory tip_sine(double l1, double l2, std::array<double, 2> center, std::array<double, 2> amplitude,
                           double omega) {
  TipSineTrajectory t;
  t.l1 = l1;
  t.l2 = l2;
  t.center = center;
  t.amplitude = amplitude;
  t.omega = omega;
  return t;
}

TEST(TipTrajectory, InverseKinematicsReproducesTheTipPathAndItsDerivatives) {
  for (bool up : {false, true}) {
    TipSineTrajectory t = tip_sine(0.3493, 0.2975, {0.55, 0.15}, {0.05, 0.03}, 0.7);
    t.elbow_up = up;
    EXPECT_EQ(t.check(10.0, 1e-3, {90, 90}), "");
    for (double time : {0.0, 1.3, 4.0}) {
      const auto r = t.at(time);
      const double x = t.l1 * std::cos(r.pos(0)) + t.l2 * std::cos(r.pos(0) + r.pos(1));
      const double y = t.l1 * std::sin(r.pos(0)) + t.l2 * std::sin(r.pos(0) + r.pos(1));
      EXPECT_NEAR(x, 0.55 + 0.05 * std::sin(0.7 * time), 1e-12);
      EXPECT_NEAR(y, 0.15 + 0.03 * std::sin(0.7 * time), 1e-12);
      EXPECT_EQ(r.pos(1) < 0, up);
      const double h = 1e-5;
      const auto rp = t.at(time + h), rm = t.at(time - h);
      FLEXARM_EXPECT_MATRIX_NEAR((rp.pos - rm.pos) / (2 * h), r.vel, 1e-7);
      FLEXARM_EXPECT_MATRIX_NEAR((rp.vel - rm.vel) / (2 * h), r.acc, 1e-6);
    }
  }
}

TEST(TipTrajectory, UnreachablePointNamesItsTime) {
  const TipSineTrajectory t = tip_sine(0.5, 0.5, {0.9, 0.0}, {0.2, 0.0}, 0.5);
  const std::string why = t.check(10.0, 1e-3, {90, 90});
  EXPECT_NE(why.find("out of reach"), std::string::npos) << why;
  // 0.9 + 0.2 sin(0.5 t) > 1 = l1 + l2 from sin(0.5 t) > 1/2, t > pi/3 = 1.0472 s: the first 1 ms grid
  // point beyond is 1.048 s
  EXPECT_NE(why.find("t = 1.0480 s"), std::string::npos) << why;
}

// The quintic blend: s(0) = 0, s(1) = 1, zero rate and acceleration at both ends, symmetric about 1/2,
// its derivatives those of s (central differences), and the peaks 15/8 and 10/sqrt(3).
TEST(MoveTrajectory, QuinticBlendHasItsBoundaryConditionsAndPeaks) {
  const auto a = quintic_blend(0.0), b = quintic_blend(1.0), m = quintic_blend(0.5);
  EXPECT_EQ(a[0], 0.0);
  EXPECT_DOUBLE_EQ(b[0], 1.0);
  for (int k = 1; k < 3; ++k) {
    EXPECT_EQ(a[static_cast<size_t>(k)], 0.0);
    EXPECT_NEAR(b[static_cast<size_t>(k)], 0.0, 1e-12);
  }
  EXPECT_DOUBLE_EQ(m[0], 0.5);
  EXPECT_DOUBLE_EQ(m[1], 15.0 / 8.0);
  const double tau_peak = 0.5 - std::sqrt(3.0) / 6.0;  // where the third derivative vanishes
  EXPECT_NEAR(quintic_blend(tau_peak)[2], 10.0 / std::sqrt(3.0), 1e-12);
  for (double tau : {0.1, 0.37, 0.8}) {
    const double h = 1e-6;
    EXPECT_NEAR((quintic_blend(tau + h)[0] - quintic_blend(tau - h)[0]) / (2 * h), quintic_blend(tau)[1], 1e-8);
    EXPECT_NEAR((quintic_blend(tau + h)[1] - quintic_blend(tau - h)[1]) / (2 * h), quintic_blend(tau)[2], 1e-7);
  }
}

// Joint and tip moves: held before the start, at the target after the end, velocities and accelerations
// the derivatives of the positions, and the tip move's path the straight line between its end points.
TEST(MoveTrajectory, JointAndTipMovesAreSmoothAndStraight) {
  JointMoveTrajectory j;
  j.from_deg = {5, -5};
  j.to_deg = {25, 10};
  j.t_start = 1.0;
  j.duration = 2.0;
  FLEXARM_EXPECT_MATRIX_NEAR(j.at(0.5).pos, Vec2(5, -5) * M_PI / 180, 1e-15);
  FLEXARM_EXPECT_MATRIX_NEAR(j.at(3.5).pos, Vec2(25, 10) * M_PI / 180, 1e-15);
  FLEXARM_EXPECT_MATRIX_NEAR(j.at(2.0).pos, Vec2(15, 2.5) * M_PI / 180, 1e-15);  // halfway at mid-time
  TipMoveTrajectory t;
  t.l1 = 0.3493;
  t.l2 = 0.2975;
  t.from = {0.55, 0.10};
  t.to = {0.40, 0.30};
  EXPECT_EQ(t.check(1e-3, {90, 90}), "");
  for (double time : {1.2, 2.0, 2.9}) {
    for (const ReferenceTrajectory* r : {static_cast<const ReferenceTrajectory*>(&j), static_cast<const ReferenceTrajectory*>(&t)}) {
      const double h = 1e-5;
      const auto x = r->at(time), xp = r->at(time + h), xm = r->at(time - h);
      FLEXARM_EXPECT_MATRIX_NEAR((xp.pos - xm.pos) / (2 * h), x.vel, 1e-7);
      FLEXARM_EXPECT_MATRIX_NEAR((xp.vel - xm.vel) / (2 * h), x.acc, 1e-5);
    }
    const auto r = t.at(time);
    const Vec2 p(t.l1 * std::cos(r.pos(0)) + t.l2 * std::cos(r.pos(0) + r.pos(1)),
                 t.l1 * std::sin(r.pos(0)) + t.l2 * std::sin(r.pos(0) + r.pos(1)));
    const Vec2 d = Vec2(0.40, 0.30) - Vec2(0.55, 0.10);
    const double along = (p - Vec2(0.55, 0.10)).dot(d) / d.squaredNorm();
    EXPECT_NEAR((p - Vec2(0.55, 0.10) - along * d).norm(), 0.0, 1e-12);  // on the line
    EXPECT_NEAR(along, quintic_blend((time - 1.0) / 2.0)[0], 1e-12);    // where the blend says
  }
  // A step: the target from t_start on.
  j.duration = 0.0;
  FLEXARM_EXPECT_MATRIX_NEAR(j.at(0.999).pos, Vec2(5, -5) * M_PI / 180, 1e-15);
  FLEXARM_EXPECT_MATRIX_NEAR(j.at(1.0).pos, Vec2(25, 10) * M_PI / 180, 1e-15);
  t.to = {0.9, 0.0};  // beyond l1 + l2 = 0.6468 m
  EXPECT_NE(t.check(1e-3, {90, 90}).find("out of reach"), std::string::npos);
}

// The step-response metrics on responses with closed forms: a first-order lag 1 - exp(-t/tau) rises
// (10 -> 90 %) in tau ln 9, settles (2 %) at tau ln 50, never overshoots; an underdamped second order
// overshoots by exp(-zeta pi / sqrt(1 - zeta^2)).
TEST(MoveMetrics, StepResponseMetricsOfKnownResponses) {
  const double tau = 0.3, zeta = 0.3, wn = 6.0, wd = wn * std::sqrt(1 - zeta * zeta), t0 = 1.0;
  Table log;
  log.columns = {"t", "theta1", "theta2", "tip_defl1", "tip_defl2"};
  for (int k = 0; k <= 800000; ++k) {
    const double t = 1e-5 * k, s = std::max(0.0, t - t0);
    const double first = t < t0 ? 0.0 : 1 - std::exp(-s / tau);
    const double second =
        t < t0 ? 0.0 : 1 - std::exp(-zeta * wn * s) * (std::cos(wd * s) + zeta / std::sqrt(1 - zeta * zeta) * std::sin(wd * s));
    log.rows.push_back({t, 2.0 * first, -0.5 * second, t < 3 ? 1e-3 : 0.0, 0.0});
  }
  const MoveMetrics m = compute_move_metrics(log, JointMove{Vec2::Zero(), Vec2(2.0, -0.5), t0, 0.0});
  ASSERT_TRUE(m.overshoot_pct[0] && m.rise_time[0] && m.settling_time[0]);
  EXPECT_NEAR(*m.overshoot_pct[0], 0.0, 1e-12);
  EXPECT_NEAR(*m.rise_time[0], tau * std::log(9.0), 2e-5);
  EXPECT_NEAR(*m.settling_time[0], tau * std::log(50.0), 2e-5);
  ASSERT_TRUE(m.overshoot_pct[1]);
  EXPECT_NEAR(*m.overshoot_pct[1], 100 * std::exp(-zeta * M_PI / std::sqrt(1 - zeta * zeta)), 1e-6);
  // Residual vibration after the move's end (t0): 1e-3 m until t = 3 s of the 7 s after.
  EXPECT_NEAR(m.residual_vibration, 1e-3 * std::sqrt(2.0 / 7.0), 1e-6);
  // A joint told not to move has no overshoot or rise time; this one ends at -0.5 rad, outside the
  // largest move's band (2 % of 2 rad) around its target 0: it never settles.
  const MoveMetrics still = compute_move_metrics(log, JointMove{Vec2::Zero(), Vec2(2.0, 0.0), t0, 0.0});
  EXPECT_FALSE(still.overshoot_pct[1]);
  EXPECT_FALSE(still.rise_time[1]);
  EXPECT_FALSE(still.settling_time[1]);
}

}  // namespace
}  // namespace flexarm
