// The CVODE simulator against physical invariants: energy conservation, energy balance (work of the
// joint torques), passivity with damping, agreement of the two Jacobian options, payload events, and
// failures reported as a status.
#include "flexarm/simulation/simulator.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <complex>

#include "flexarm/control/joint_pd.hpp"
#include "flexarm/model/arm_dynamics.hpp"

#include "deluca_arm.hpp"
#include "test_support.hpp"

namespace flexarm {
namespace {

using testing::deluca;

class ZeroTorque final : public Controller {
 public:
  Vec2 torque(double, const Eigen::Ref<const Vec>&, const JointReference&, double) override { return Vec2::Zero(); }
  std::string name() const override { return "zero"; }
};

SimulationSetup free_motion(const ArmModel& model, double t_end, double rtol, double atol) {
  SimulationSetup s;
  s.options.t_end = t_end;
  s.options.rtol = rtol;
  s.options.atol = atol;
  s.options.output_period = 0.01;
  s.options.control_period = 0.01;
  s.options.saturate = false;
  s.payload = PayloadSchedule(model.params().payload, {});
  s.x0 = Vec::Zero(model.nx());
  const int n = model.nq();
  s.x0(0) = 0.3;
  s.x0(1) = -0.5;
  s.x0(2) = 0.01;
  s.x0(n - 1) = -0.002;
  s.x0(n) = 1.0;      // spinning base
  s.x0(n + 1) = -2.0;
  s.x0(n + 2) = 0.05;
  return s;
}

std::vector<double> column(const SimulationLog& log, const std::string& name) {
  const int c = log.column(name);
  EXPECT_GE(c, 0) << name;
  std::vector<double> v;
  for (const auto& r : log.rows) v.push_back(r[static_cast<size_t>(c)]);
  return v;
}

TEST(Simulator, LogHasTheDocumentedColumnsAndTimes) {
  const ArmModel model(deluca());
  ZeroTorque zero;
  const auto res = simulate(model, free_motion(model, 1.0, 1e-8, 1e-10), zero);
  ASSERT_TRUE(res.ok()) << res.message;
  const std::vector<std::string> head = {"t", "theta1", "theta2", "delta1_1", "delta1_2", "delta2_1", "delta2_2",
                                         "dtheta1", "dtheta2", "ddelta1_1", "ddelta1_2", "ddelta2_1", "ddelta2_2",
                                         "tau1", "tau2", "payload", "tip_x", "tip_y", "tip_defl1", "tip_defl2",
                                         "energy"};
  ASSERT_GE(res.log.columns.size(), head.size());
  for (size_t i = 0; i < head.size(); ++i) EXPECT_EQ(res.log.columns[i], head[i]);
  const auto t = column(res.log, "t");
  ASSERT_EQ(t.size(), 101u);
  for (size_t i = 0; i < t.size(); ++i) EXPECT_NEAR(t[i], 0.01 * static_cast<double>(i), 1e-12);
}

class FreeMotion : public ::testing::TestWithParam<InertiaExpansion> {};

TEST_P(FreeMotion, UndampedMotionConservesEnergy) {
  // Each inertia expansion is a Lagrangian system of its own B(q): its energy is conserved.
  ArmParams p = deluca();
  p.inertia_expansion = GetParam();
  const ArmModel model(p);
  ZeroTorque zero;
  const auto res = simulate(model, free_motion(model, 5.0, 1e-12, 1e-14), zero);
  ASSERT_TRUE(res.ok()) << res.message;
  const auto e = column(res.log, "energy");
  double worst = 0.0;
  for (double v : e) worst = std::max(worst, std::abs(v - e.front()) / e.front());
  EXPECT_LE(worst, 1e-8);
  // Not a trivial run: the arm moved and the links vibrated.
  const auto th2 = column(res.log, "theta2"), w2 = column(res.log, "tip_defl2");
  EXPECT_GT(std::abs(th2.back() - th2.front()), 1.0);
  EXPECT_GT(*std::max_element(w2.begin(), w2.end()), 1e-3);
}

INSTANTIATE_TEST_SUITE_P(Expansions, FreeMotion,
                         ::testing::Values(InertiaExpansion::kConsistent, InertiaExpansion::kDeLucaSiciliano),
                         [](const ::testing::TestParamInfo<InertiaExpansion>& p) { return std::string(to_string(p.param)); });

TEST(Simulator, EnergyChangeEqualsTheWorkOfTheJointTorques) {
  // dE/dt = tau . thetadot (no damping): integrate the power over the log with the trapezoid rule on
  // a fine output grid and compare. This checks that tau enters exactly as the generalised force of
  // theta1, theta2 (theta2 measured from the tangent at link 1's tip).
  const ArmModel model(deluca());
  auto setup = free_motion(model, 2.0, 1e-11, 1e-13);
  setup.options.output_period = 1e-4;
  setup.options.control_period = 0.1;
  TorqueProfile profile({0.0, 0.5, 1.2}, {Vec2(0.2, -0.05), Vec2(-0.3, 0.1), Vec2(0.05, 0.02)});
  const auto res = simulate(model, setup, profile);
  ASSERT_TRUE(res.ok()) << res.message;
  const auto t = column(res.log, "t"), e = column(res.log, "energy");
  const auto tau1 = column(res.log, "tau1"), tau2 = column(res.log, "tau2");
  const auto w1 = column(res.log, "dtheta1"), w2 = column(res.log, "dtheta2");
  double work = 0.0;
  for (size_t i = 1; i < t.size(); ++i) {
    // torque is constant on [t_{i-1}, t_i) : use the value held there
    const double p0 = tau1[i - 1] * w1[i - 1] + tau2[i - 1] * w2[i - 1];
    const double p1 = tau1[i - 1] * w1[i] + tau2[i - 1] * w2[i];
    work += 0.5 * (t[i] - t[i - 1]) * (p0 + p1);
  }
  const double dE = e.back() - e.front();
  EXPECT_GT(std::abs(work), 0.05);
  EXPECT_NEAR(dE, work, 1e-6 * std::abs(work));
}

TEST(Simulator, DampingDissipatesEnergyMonotonically) {
  ArmParams p = deluca();
  p.damping.modal_zeta = 0.05;
  p.damping.joint_viscous = {0.02, 0.01};
  const ArmModel model(p);
  ZeroTorque zero;
  const auto res = simulate(model, free_motion(model, 3.0, 1e-10, 1e-12), zero);
  ASSERT_TRUE(res.ok()) << res.message;
  const auto e = column(res.log, "energy");
  for (size_t i = 1; i < e.size(); ++i) EXPECT_LE(e[i], e[i - 1] * (1 + 1e-9)) << "row " << i;
  EXPECT_LT(e.back(), 0.9 * e.front());
}

TEST(Simulator, AnalyticAndDifferenceQuotientJacobiansGiveTheSameTrajectory) {
  const ArmModel model(deluca());
  ZeroTorque z1, z2;
  auto a = free_motion(model, 2.0, 1e-10, 1e-12);
  a.options.method = "bdf";  // CVODE's Newton iteration is what uses a Jacobian
  auto b = a;
  b.options.analytic_jacobian = false;
  const auto ra = simulate(model, a, z1), rb = simulate(model, b, z2);
  ASSERT_TRUE(ra.ok() && rb.ok());
  EXPECT_EQ(ra.stats.rhs_evals_jacobian, 0);
  EXPECT_GT(rb.stats.rhs_evals_jacobian, 0);
  ASSERT_EQ(ra.log.rows.size(), rb.log.rows.size());
  for (size_t i = 0; i < ra.log.rows.size(); ++i)
    for (size_t c = 1; c < 13; ++c) EXPECT_NEAR(ra.log.rows[i][c], rb.log.rows[i][c], 1e-7);
}

TEST(Simulator, PayloadStepKeepsTheStateAndJumpsTheKineticEnergyByTheMassChange) {
  const ArmModel model(deluca());
  auto s = free_motion(model, 1.0, 1e-11, 1e-13);
  s.options.output_period = 0.005;
  PayloadParams heavy{0.4, 0.002};
  s.payload = PayloadSchedule(model.params().payload, {{0.5025, heavy}});  // not on a sample or output time
  ZeroTorque zero;
  const auto res = simulate(model, s, zero);
  ASSERT_TRUE(res.ok()) << res.message;
  EXPECT_EQ(res.stats.reinits, 1);
  const auto pay = column(res.log, "payload"), t = column(res.log, "t"), e = column(res.log, "energy");
  size_t k = 0;
  while (t[k] < 0.5025) ++k;
  EXPECT_EQ(pay[k - 1], 0.1);
  EXPECT_EQ(pay[k], 0.4);
  // Energy is conserved on each side of the step (no damping, no torque), and jumps at it.
  for (size_t i = 1; i < k; ++i) EXPECT_NEAR(e[i], e[0], 1e-8 * e[0]);
  for (size_t i = k + 1; i < e.size(); ++i) EXPECT_NEAR(e[i], e[k], 1e-8 * e[k]);
  EXPECT_GT(e[k], e[0] * (1 + 1e-4));
}

class EveryMethod : public ::testing::TestWithParam<std::string> {};

TEST_P(EveryMethod, IntegratorFailureIsAStatusNotACrash) {
  const ArmModel model(deluca());
  auto s = free_motion(model, 1.0, 1e-10, 1e-12);
  s.options.method = GetParam();
  s.options.max_steps = 2;
  ZeroTorque zero;
  SimulationResult res;
  ASSERT_NO_THROW(res = simulate(model, s, zero));
  EXPECT_EQ(res.status, SimulationStatus::kIntegratorFailure);
  const bool cvode = GetParam() == "bdf" || GetParam() == "adams";
  const char* flag = cvode ? "CV_TOO_MUCH_WORK" : GetParam() == "hold_dp5" ? "HOLD_RK_TOO_MUCH_WORK" : "ARK_TOO_MUCH_WORK";
  EXPECT_NE(res.message.find(flag), std::string::npos) << res.message;
  EXPECT_LT(res.t_reached, 1.0);
}

TEST_P(EveryMethod, ClosedLoopSampledRunAgreesWithATightBdfReference) {
  // A torque held for 10 ms that changes at every sample, and a payload step between samples: each
  // method ends within 1e-6 (relative) of BDF at rtol 1e-12: the explicit pairs at rtol 1e-8 (measured
  // 1.8e-7 dopri5, 1.8e-8 fehlberg78), CVODE's multistep methods at rtol 1e-10 (their global error grows
  // with the step count: 3.7e-6 at rtol 1e-8).
  const ArmModel model(deluca());
  auto run = [&](const std::string& method, double rtol, double atol) {
    auto s = free_motion(model, 3.0, rtol, atol);
    s.options.method = method;
    s.payload = PayloadSchedule(model.params().payload, {{1.2345, PayloadParams{0.3, 0.001}}});
    std::vector<double> t;
    std::vector<Vec2> tau;
    for (int k = 0; k < 300; ++k) {
      t.push_back(0.01 * k);
      tau.emplace_back(0.05 * std::sin(0.7 * k), 0.02 * std::cos(0.5 * k));
    }
    TorqueProfile profile(t, tau);
    const auto r = simulate(model, s, profile);
    EXPECT_TRUE(r.ok()) << method << ": " << r.message;
    Vec x(model.nx());
    for (int i = 0; i < model.nx(); ++i) x(i) = r.log.rows.back()[static_cast<size_t>(1 + i)];
    return x;
  };
  const bool cvode = GetParam() == "bdf" || GetParam() == "adams";
  const Vec ref = run("bdf", 1e-12, 1e-14);
  const Vec x = cvode ? run(GetParam(), 1e-10, 1e-12) : run(GetParam(), 1e-8, 1e-10);
  FLEXARM_EXPECT_MATRIX_NEAR(x, ref, 1e-6 * ref.norm()) << GetParam();
}

INSTANTIATE_TEST_SUITE_P(Methods, EveryMethod, ::testing::ValuesIn(simulation_methods()),
                         [](const ::testing::TestParamInfo<std::string>& p) { return p.param; });

class ThrowingController final : public Controller {
 public:
  Vec2 torque(double t, const Eigen::Ref<const Vec>&, const JointReference&, double) override {
    if (t > 0.25) throw std::runtime_error("no stabilising solution at this payload");
    return Vec2::Zero();
  }
  std::string name() const override { return "throws"; }
};

TEST(Simulator, AControllerThatThrowsEndsTheRunWithAStatusNotACrash) {
  const ArmModel model(deluca());
  ThrowingController c;
  SimulationResult res;
  ASSERT_NO_THROW(res = simulate(model, free_motion(model, 1.0, 1e-8, 1e-10), c));
  EXPECT_EQ(res.status, SimulationStatus::kControllerFailure);
  EXPECT_NE(res.message.find("no stabilising solution"), std::string::npos) << res.message;
  EXPECT_NEAR(res.t_reached, 0.26, 1e-9);
  EXPECT_FALSE(res.log.rows.empty());
}

TEST(Simulator, TorqueSaturationIsAppliedAndCounted) {
  const ArmModel model(deluca());
  auto s = free_motion(model, 0.5, 1e-8, 1e-10);
  s.options.saturate = true;
  s.options.control_period = 0.01;
  const double lim1 = model.params().actuators.torque_limit(0);
  TorqueProfile big({0.0}, {Vec2(10 * lim1, 0.0)});
  const auto res = simulate(model, s, big);
  ASSERT_TRUE(res.ok());
  EXPECT_EQ(res.saturated_samples, 50);
  for (double v : column(res.log, "tau1")) EXPECT_DOUBLE_EQ(v, lim1);
  for (double v : column(res.log, "tau1_cmd")) EXPECT_DOUBLE_EQ(v, 10 * lim1);
}

TEST(Simulator, JointPDTracksTheSlowSineOnTheNominalPlant) {
  // PD on the De Luca arm (2 % modal damping), 10 deg sine at 0.5 rad/s, started on the reference.
  // Rigid estimate of the steady error of joint 1: the load b11 a w^2 + b12 a w^2 through the PD,
  // |e1| ~ (b11 + b12) a w^2 / |kp - b11 w^2 + i kd w|. Bound: twice that (flexibility, coupling).
  ArmParams p = deluca();
  p.damping.modal_zeta = 0.02;
  const ArmModel model(p);
  SimulationSetup s;
  s.options.t_end = 10.0;
  s.payload = PayloadSchedule(model.params().payload, {});
  auto sine = std::make_shared<SineTrajectory>();
  sine->omega = {0.5, 0.5};
  s.trajectory = sine;
  s.x0 = Vec::Zero(model.nx());
  s.x0(model.nq()) = sine->at(0.0).vel(0);
  s.x0(model.nq() + 1) = sine->at(0.0).vel(1);
  // Joint-2 gains respect the sampled-data limit kd < 2 m_app / dt, m_app = 1/(B^-1)_22 = 2.3e-4 kg m^2
  // (the inertia joint 2 sees at high frequency, when link 1's tip is free to twist): kd2 = 1.5 makes
  // the 1 ms zero-order-hold loop oscillate at the Nyquist frequency and saturate (docs/MODEL.md).
  PDController pd(Vec2(20.0, 2.0), Vec2(6.0, 0.3));
  const auto res = simulate(model, s, pd);
  ASSERT_TRUE(res.ok()) << res.message;
  const double a = 10 * M_PI / 180, w = 0.5;
  const auto e1 = column(res.log, "e1");
  double worst = 0.0;
  for (size_t i = e1.size() / 2; i < e1.size(); ++i) worst = std::max(worst, std::abs(e1[i]));
  Mat B;
  mass_matrix(model.nominal_inertia(), Vec::Zero(model.nq()), B);
  const double rigid = (B(0, 0) + B(0, 1)) * a * w * w / std::abs(std::complex<double>(20.0 - B(0, 0) * w * w, 6.0 * w));
  EXPECT_LT(worst, 2.0 * rigid);
  EXPECT_GT(worst, 0.0);
}

}  // namespace
}  // namespace flexarm

namespace flexarm {
namespace {


TEST(Simulator, HugeDeflectionsAreReportedAsSingularInertia) {
  // The first-order inertia matrix is positive definite only for small deflections; starting with a
  // deflection of the order of the link length must end in a status, not a crash or a wrong "ok".
  // CVODE's implicit steps reach the singular B; an explicit pair, whose stable step shrinks as B
  // loses definiteness, runs out of steps first and says so (with the advice to use bdf).
  const ArmModel model(deluca());
  for (const char* method : {"bdf", "dopri5", "hold_dp5"}) {
    auto s = free_motion(model, 1.0, 1e-8, 1e-10);
    s.options.method = method;
    if (std::string(method) != "bdf") s.options.max_steps = 20000;
    s.x0.setZero();
    s.x0(2) = 3.0;
    s.x0(3) = -3.0;
    ZeroTorque zero;
    const auto res = simulate(model, s, zero);
    EXPECT_FALSE(res.ok()) << method;
    if (std::string(method) == "bdf") {
      EXPECT_EQ(res.status, SimulationStatus::kSingularInertia) << res.message;
    } else {
      EXPECT_TRUE(res.status == SimulationStatus::kSingularInertia ||
                  (res.status == SimulationStatus::kIntegratorFailure &&
                   res.message.find("method: bdf") != std::string::npos))
          << res.message;
    }
  }
}

}  // namespace
}  // namespace flexarm

// The per-hold Runge–Kutta integrator (src/solvers/hold_rk_integrator) on a linear system whose
// zero-order-hold solution is known exactly (core/zoh): x' = A x + B u, u held over each period.
#include "flexarm/core/zoh.hpp"
#include "solvers/hold_rk_integrator.hpp"

namespace flexarm {
namespace {

class HeldLinearSystem final : public solvers::OdeSystem {
 public:
  HeldLinearSystem(Mat A, Mat B, bool updates) : A_(std::move(A)), B_(std::move(B)), updates_(updates) {
    u = Vec::Zero(B_.cols());
    u_eval_ = u;
  }
  int rhs(double, const double* y, double* ydot) override {
    ++evaluations;
    Eigen::Map<Vec>(ydot, A_.rows()) = A_ * Eigen::Map<const Vec>(y, A_.rows()) + B_ * u;
    u_eval_ = u;
    return 0;
  }
  int jacobian(double, const double*, double*) override { return -1; }
  bool has_jacobian() const override { return false; }
  bool rhs_after_input_change(double* ydot) override {
    if (!updates_) return false;
    Eigen::Map<Vec>(ydot, A_.rows()) += B_ * (u - u_eval_);
    u_eval_ = u;
    return true;
  }
  Vec u;
  long evaluations{0};

 private:
  Mat A_, B_;
  Vec u_eval_;
  bool updates_;
};

// A lightly damped 2-mode oscillator driven by two held inputs (the arm's structure: x = [q; qd]).
struct HeldCase {
  Mat A, B;
  HeldCase() : A(Mat::Zero(4, 4)), B(Mat::Zero(4, 2)) {
    A.topRightCorner(2, 2).setIdentity();
    A.bottomLeftCorner(2, 2) << -400.0, 30.0, 30.0, -2500.0;  // 3.2 Hz and 8 Hz
    A.bottomRightCorner(2, 2) << -0.5, 0.0, 0.0, -1.0;
    B.bottomRows(2) << 1.0, 0.2, -0.3, 2.0;
  }
  Vec input(double t) const { return Vec2(std::sin(37.0 * t), std::cos(91.0 * t)); }  // held from t
};

/// Integrates `samples` holds of period dt; returns the worst error against the exact ZOH samples
/// relative to the largest state.
double held_run_error(const HeldCase& c, double dt, long samples, double rtol, bool updates, long* evals = nullptr,
                      solvers::OdeStats* stats = nullptr) {
  HeldLinearSystem sys(c.A, c.B, updates);
  solvers::ErkOptions o;
  o.rtol = rtol;
  o.atol = rtol * 1e-3;
  solvers::HoldRkIntegrator integ(sys, 4, o);
  Mat Ad, Bd;
  zoh_discretize(c.A, c.B, dt, Ad, Bd);
  Vec x = Vec::Zero(4), exact = Vec::Zero(4);
  x(0) = 0.01;
  exact = x;
  EXPECT_TRUE(integ.reinit(0.0, x).ok());
  double worst = 0.0, scale = 0.0;
  double t = 0.0;
  for (long k = 0; k < samples; ++k) {
    const double tk = dt * static_cast<double>(k), tn = dt * static_cast<double>(k + 1);
    sys.u = c.input(tk);
    EXPECT_TRUE(integ.input_changed(t, x).ok());  // k = 0 too: reinit() evaluated the zero input
    const auto st = integ.advance(tn, tn, t, x);
    EXPECT_TRUE(st.ok()) << st.name << " " << st.message;
    EXPECT_EQ(t, tn);
    exact = Ad * exact + Bd * sys.u;
    worst = std::max(worst, (x - exact).cwiseAbs().maxCoeff());
    scale = std::max(scale, exact.cwiseAbs().maxCoeff());
  }
  if (evals) *evals = sys.evaluations;
  if (stats) *stats = integ.stats();
  return worst / scale;
}

TEST(HoldRkIntegrator, ReachesTheExactZeroOrderHoldSolutionAtItsTolerance) {
  const HeldCase c;
  for (double rtol : {1e-6, 1e-9, 1e-12}) {
    const double err = held_run_error(c, 1e-3, 2000, rtol, true);
    EXPECT_LT(err, 10 * rtol) << rtol;
  }
}

TEST(HoldRkIntegrator, OneStepPerHoldConvergesAtTheFifthOrder) {
  // With a tolerance that accepts every step the integrator takes exactly one Dormand–Prince step per
  // hold (after the few growing steps of the first one): the global error over a fixed time then falls
  // as dt^5 (the table is ARKODE's, the loop ours).
  const HeldCase c;
  solvers::OdeStats s1, s2;
  const double e1 = held_run_error(c, 2e-3, 500, 1e6, true, nullptr, &s1);
  const double e2 = held_run_error(c, 1e-3, 1000, 1e6, true, nullptr, &s2);
  EXPECT_LE(s1.steps, 500 + 5);
  EXPECT_LE(s2.steps, 1000 + 5);
  EXPECT_EQ(s1.err_test_fails, 0);
  EXPECT_GT(e1 / e2, 0.7 * 32) << e1 << " " << e2;
  EXPECT_LT(e1 / e2, 1.3 * 32) << e1 << " " << e2;
}

TEST(HoldRkIntegrator, TheInputUpdateReplacesTheFirstStageAndChangesNothingElse) {
  // First-same-as-last with the input's affine update: six evaluations per hold instead of seven, and
  // the same solution as evaluating the first stage anew, to rounding.
  const HeldCase c;
  long with = 0, without = 0;
  solvers::OdeStats s;
  const double e_with = held_run_error(c, 1e-3, 2000, 1e-9, true, &with, &s);
  const double e_without = held_run_error(c, 1e-3, 2000, 1e-9, false, &without);
  EXPECT_EQ(s.input_updates, 2000);
  EXPECT_EQ(s.reinits, 0);
  EXPECT_EQ(with, 1 + 6 * (s.steps + s.err_test_fails));
  EXPECT_EQ(without, with + 2000);
  EXPECT_NEAR(e_with, e_without, 1e-12);
}

TEST(HoldRkIntegrator, DenseOutputInsideAStepIsTheCubicHermiteInterpolant) {
  // One hold of 10 ms on the oscillator, asked for at 2.5 ms first: the interpolated state is within
  // the cubic interpolant's error of the exact solution, and the end state is the step's own.
  const HeldCase c;
  HeldLinearSystem sys(c.A, c.B, true);
  solvers::ErkOptions o;
  o.rtol = 1e-10;
  o.atol = 1e-13;
  solvers::HoldRkIntegrator integ(sys, 4, o);
  Vec x0 = Vec::Zero(4);
  x0(0) = 0.01;
  sys.u = Vec2(1.0, -0.5);
  ASSERT_TRUE(integ.reinit(0.0, x0).ok());
  Vec x;
  double t = 0.0;
  ASSERT_TRUE(integ.advance(2.5e-3, 1e-2, t, x).ok());
  EXPECT_EQ(t, 2.5e-3);
  Mat Ad, Bd;
  zoh_discretize(c.A, c.B, 2.5e-3, Ad, Bd);
  const Vec exact_mid = Ad * x0 + Bd * sys.u;
  const double h = integ.stats().steps > 0 ? 1e-2 / static_cast<double>(integ.stats().steps) : 1e-2;
  const double fourth = (c.A * c.A * c.A * c.A).norm() * x0.norm() + 1.0;  // |y''''| scale
  EXPECT_LT((x - exact_mid).norm(), std::pow(h, 4) * fourth) << (x - exact_mid).norm();
  ASSERT_TRUE(integ.advance(1e-2, 1e-2, t, x).ok());
  zoh_discretize(c.A, c.B, 1e-2, Ad, Bd);
  EXPECT_LT((x - (Ad * x0 + Bd * sys.u)).norm(), 1e-10 * x0.norm());
}

}  // namespace
}  // namespace flexarm
