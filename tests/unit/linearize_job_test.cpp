// The linearize job as a library call: its model against the arm's own linearisation and ZOH, its
// zeros against the locked-joint eigenproblem, its loop against a direct evaluation, its option errors.
#include "flexarm/linearize_job/linearize_job.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "flexarm/core/error.hpp"
#include "flexarm/core/zoh.hpp"
#include "flexarm/model/arm_dynamics.hpp"
#include "flexarm/schema/problem.hpp"
#include "flexarm/schema/problem_keys.hpp"
#include "flexarm/schema/problem_setup.hpp"
#include "flexarm/control/modal_lqr.hpp"
#include "test_support.hpp"

namespace flexarm {
namespace {

const std::string kSource = FLEXARM_SOURCE_DIR;

/// The paper arm's loop with a controller of problems/paper.yaml, on 40 frequency points.
LinearizeReport paper_loop(const std::string& controller) {
  LinearizeOptions o;
  o.controller = controller;
  o.points = 40;
  return linearize_problem(load_problem(kSource + "/problems/paper.yaml"), o);
}

TEST(LinearizeJob, TheModelIsTheArmsLinearisationAndItsZeroOrderHold) {
  const Problem p = load_problem(kSource + "/problems/paper.yaml");
  LinearizeOptions o;
  o.q = {0.3, -0.2, 0, 0, 0, 0};
  o.outputs = {"theta1", "theta2"};
  o.points = 50;
  const LinearizeReport r = linearize_problem(p, o);
  ASSERT_TRUE(r.ok()) << r.message;
  const ArmModel model(p.plant);
  const Vec q = Eigen::Map<const Vec>(o.q.data(), 6);
  const Linearization lin = linearize(model, model.inertia_terms(r.payload), q, Vec::Zero(6), Vec2::Zero());
  EXPECT_EQ((r.continuous.A - lin.A).norm(), 0.0);
  EXPECT_EQ((r.continuous.B - lin.Bu).norm(), 0.0);
  Mat Ad, Bd;
  zoh_discretize(lin.A, lin.Bu, p.simulation.control_period, Ad, Bd);
  EXPECT_EQ((r.sampled.A - Ad).norm(), 0.0);
  EXPECT_EQ((r.sampled.B - Bd).norm(), 0.0);
  EXPECT_EQ(r.poles.size(), 12u);
  EXPECT_EQ(r.pairs.size(), 4u);
  EXPECT_EQ(r.omega.size(), 50u);
  EXPECT_TRUE(std::isnan(r.spectral_radius));  // no loop
  // torque -> joint angle is square: its zeros are the joint-locked arm's modes (another eigenproblem).
  ASSERT_TRUE(r.transmission_zeros.has_value());
  const Vec locked = locked_joint_frequencies_hz(model, model.inertia_terms(r.payload), q);
  const std::vector<Root> z = roots_of(*r.transmission_zeros, 0);
  ASSERT_EQ(z.size(), 2 * static_cast<size_t>(locked.size()));
  for (Eigen::Index k = 0; k < locked.size(); ++k)
    EXPECT_NEAR(z[2 * static_cast<size_t>(k)].freq_hz, locked(k), 1e-8 * locked(k)) << k;
}

// The two joint angles alone mean zero deflections; a joint beyond its limit is refused as simulate's
// initial configuration is.
TEST(LinearizeJob, JointAnglesAloneAreTheUndeflectedArmWithinTheJointLimits) {
  const Problem p = load_problem(kSource + "/problems/paper.yaml");
  LinearizeOptions two, all;
  two.q = {0.3, -0.2};
  all.q = {0.3, -0.2, 0, 0, 0, 0};
  two.points = all.points = 20;
  const LinearizeReport a = linearize_problem(p, two), b = linearize_problem(p, all);
  EXPECT_EQ(a.q, b.q);
  EXPECT_EQ((a.continuous.A - b.continuous.A).norm(), 0.0);
  LinearizeOptions far;
  far.q = {0.0, 4.0};  // 229 degrees
  try {
    (void)linearize_problem(p, far);
    ADD_FAILURE() << "a joint angle beyond its limit was linearised";
  } catch (const OptionError& e) {
    EXPECT_NE(std::string(e.what()).find("outside its limit"), std::string::npos) << e.what();
  }
}

TEST(LinearizeJob, TheBrokenLoopIsTheDirectTransferAndTheRadiusTheClosedLoops) {
  const LinearizeReport r = paper_loop("pd");
  ASSERT_TRUE(r.loop.has_value());
  const SampledLoop& L = *r.loop;
  EXPECT_DOUBLE_EQ(r.spectral_radius, (L.Ad + L.Bd * L.Kc).eigenvalues().cwiseAbs().maxCoeff());
  EXPECT_EQ(r.ok(), r.spectral_radius < 1.0);
  ASSERT_EQ(r.loops.size(), 2u);
  const size_t k = 10;
  const double w = r.omega[k];
  ASSERT_LT(w, M_PI / r.T);
  const Complex zk = std::exp(Complex(0.0, w * r.T));
  for (int i = 0; i < 2; ++i) {
    const Eigen::MatrixXcd Ao = (L.Ad + L.Bd.col(1 - i) * L.Kc.row(1 - i)).cast<Complex>();
    const Eigen::MatrixXcd zI = zk * Eigen::MatrixXcd::Identity(Ao.rows(), Ao.cols());
    const Complex direct = (-L.Kc.row(i).cast<Complex>() * (zI - Ao).partialPivLu().solve(L.Bd.col(i).cast<Complex>()))(0, 0);
    EXPECT_LT(std::abs(r.loops[static_cast<size_t>(i)].response[k] - direct), 1e-9 * std::abs(direct)) << i;
  }
}

TEST(LinearizeJob, BadOptionsAreOptionErrorsThatNameTheOption) {
  const Problem p = load_problem(kSource + "/problems/paper.yaml");
  auto error_of = [&](LinearizeOptions o) -> OptionError {
    try {
      (void)linearize_problem(p, o);
    } catch (const OptionError& e) {
      return e;
    }
    ADD_FAILURE() << "no OptionError";
    return OptionError("none", "");
  };
  LinearizeOptions o;
  o.outputs = {"theta1", "speed"};
  EXPECT_EQ(error_of(o).options(), std::vector<std::string>{"outputs"});
  EXPECT_NE(std::string(error_of(o).what()).find("option outputs: 'speed' is not an output"), std::string::npos);
  o = {};
  o.q = {0.1, 0, 0, 0, 0, 0};
  o.controller = "pd";
  EXPECT_EQ(error_of(o).message_with("--").rfind("--q and --controller: ", 0), 0u) << error_of(o).message_with("--");
  o = {};
  o.q = {0, 0, 1e-3, 0, 0, 0};
  EXPECT_NE(std::string(error_of(o).what()).find("deflections must be zero"), std::string::npos);
  o = {};
  o.points = 3;
  EXPECT_EQ(error_of(o).message_with("--"), "--points 3: must be in [10, 100000]");
}

TEST(LinearizeJob, StepAndImpulseAreTheSampledLoopsAndSettleToItsDcGain) {
  const LinearizeReport r = paper_loop("lqr");
  ASSERT_TRUE(r.ok());
  ASSERT_EQ(r.step.columns.size(), 1 + r.pairs.size());
  EXPECT_NEAR(r.response_time, -5.0 * r.T / std::log(r.spectral_radius), 1e-12);
  // The impulse (1 N m s over one hold) is the step's difference over T, sample by sample.
  for (size_t k = 1; k < r.step.rows.size(); k += 97)
    for (size_t c = 1; c < r.step.columns.size(); ++c)
      EXPECT_NEAR(r.impulse.rows[k][c], (r.step.rows[k][c] - r.step.rows[k - 1][c]) / r.T,
                  1e-9 * (1 + std::abs(r.impulse.rows[k][c])));
  // After five time constants the step is within e^-5 of the closed loop's DC gain C (I - Acl)^-1 B.
  const Mat Acl = r.loop->closed();
  const Mat dc = r.sampled.C * (Mat::Identity(Acl.rows(), Acl.cols()) - Acl).partialPivLu().solve(r.loop->Bd);
  for (size_t c = 0; c < r.pairs.size(); ++c) {
    const auto [j, i] = r.pairs[c];
    const double final = r.step.rows.back()[c + 1], expected = dc(i, j);
    EXPECT_NEAR(final, expected, 0.01 * dc.col(j).cwiseAbs().maxCoeff() + 1e-12) << r.step.columns[c + 1];
  }
  // Singular values: as many as min(ny, nu), descending.
  ASSERT_EQ(r.plant_sigma.size(), r.omega.size());
  EXPECT_EQ(r.plant_sigma[3].size(), 2u);
  EXPECT_GE(r.plant_sigma[3][0], r.plant_sigma[3][1]);
  EXPECT_EQ(r.sigma_S_in.size(), r.omega.size());
  EXPECT_TRUE(r.sigma_S_out.empty());  // a state feedback has no readings
}

/// The LQG loop of paper_sensors.yaml (lqr through encoders, strain gauges and the Kalman filter).
struct LqgLoop {
  Problem p = load_problem(kSource + "/problems/paper_sensors.yaml");
  LinearizeReport r;
  LqgLoop() {
    LinearizeOptions o;
    o.controller = "lqr";
    o.points = 60;
    r = linearize_problem(p, o);
  }
};

TEST(LinearizeJob, TheLqgLoopsPolesAreTheRegulatorsAndTheFiltersSeparately) {
  const LqgLoop l;
  const LinearizeReport& r = l.r;
  ASSERT_TRUE(r.ok()) << r.message;
  ASSERT_TRUE(r.loop && r.loop->compensator);
  EXPECT_EQ(r.compensator_states, 12);
  // The separation principle, from the controller's own design (not from the compensator): the closed
  // loop's poles are those of Ad - Bd K and of (I - L C) Ad.
  const ArmModel model(l.p.plant);
  const auto c = make_controller("lqr", l.p, model);
  const auto& lqr = dynamic_cast<const ModalLqr&>(*c);
  const Mat& Ad = lqr.design().sampled.Ad;
  const Mat& Bd = lqr.design().sampled.Bd;
  const Mat& L = lqr.estimator().gain();
  const Mat& C = lqr.estimator().sensors().C;
  const Eigen::VectorXcd reg = (Ad - Bd * lqr.design().K).eigenvalues();
  const Eigen::VectorXcd fil = ((Mat::Identity(12, 12) - L * C) * Ad).eigenvalues();
  std::vector<Complex> expected(reg.data(), reg.data() + reg.size());
  expected.insert(expected.end(), fil.data(), fil.data() + fil.size());
  ASSERT_EQ(r.closed_loop_poles.size(), expected.size());
  for (const Root& pole : r.closed_loop_poles) {
    double nearest = INFINITY;
    for (const Complex& e : expected) nearest = std::min(nearest, std::abs(pole.value - e));
    EXPECT_LT(nearest, 1e-9) << pole.value;
  }
  // Margins at both inputs and at each of the four readings, finite and positive.
  ASSERT_EQ(r.loops.size(), 2u);
  ASSERT_EQ(r.output_loops.size(), 4u);
  EXPECT_EQ(r.output_loops[2].break_at, "strain1");
  for (const auto* loops : {&r.loops, &r.output_loops})
    for (const BrokenLoop& b : *loops) {
      EXPECT_TRUE(b.margins.closed_loop_stable) << b.break_at;
      EXPECT_GT(b.margins.disk_alpha, 0.1) << b.break_at;
    }
  // The MIMO margin perturbs every channel at once: never above the loop-at-a-time ones.
  for (const BrokenLoop& b : r.loops) EXPECT_LE(r.mimo_inputs.alpha, b.margins.disk_alpha * (1 + 1e-3)) << b.break_at;
  for (const BrokenLoop& b : r.output_loops) EXPECT_LE(r.mimo_outputs.alpha, b.margins.disk_alpha * (1 + 1e-3)) << b.break_at;
  EXPECT_GT(r.mimo_inputs.alpha, 0.0);
  EXPECT_GE(r.mimo_inputs.peak_S, 1.0);
}

TEST(LinearizeJob, TheLqgLoopBrokenAtEachChannelIsTheTransferOfCompensatorAndPlant) {
  const LqgLoop l;
  const LinearizeReport& r = l.r;
  ASSERT_TRUE(r.loop && r.loop->compensator);
  const auto& k = *r.loop->compensator;
  StateSpace P, K;
  P.A = r.loop->Ad;
  P.B = r.loop->Bd;
  P.C = k.measurement;
  P.D = Mat::Zero(4, 2);
  K.A = k.A;
  K.B = k.B;
  K.C = k.C;
  K.D = k.D;
  P.T = K.T = r.T;
  for (const size_t idx : {size_t{5}, size_t{25}, size_t{45}}) {
    const double w = r.omega[idx];
    if (w > M_PI / r.T) continue;
    const CMat Pw = frequency_response(P, w), Kw = frequency_response(K, w);
    // u = K y, y = P u. At input i with the other input closed: u_o = M_oi v + M_oo u_o.
    const CMat M = Kw * Pw;
    for (int i = 0; i < 2; ++i) {
      const int o = 1 - i;
      const Complex direct = -(M(i, i) + M(i, o) * M(o, i) / (1.0 - M(o, o)));
      EXPECT_LT(std::abs(r.loops[static_cast<size_t>(i)].response[idx] - direct), 1e-7 * std::abs(direct)) << w << " " << i;
    }
    // At reading j with the others closed: y_o = N_oj v + N_oo y_o.
    const CMat N = Pw * Kw;
    for (int j = 0; j < 4; ++j) {
      std::vector<int> others;
      for (int x = 0; x < 4; ++x)
        if (x != j) others.push_back(x);
      CMat Noo(3, 3), Noj(3, 1), Njo(1, 3);
      for (int a = 0; a < 3; ++a) {
        Noj(a, 0) = N(others[a], j);
        Njo(0, a) = N(j, others[a]);
        for (int b = 0; b < 3; ++b) Noo(a, b) = N(others[a], others[b]);
      }
      const Complex direct = -(N(j, j) + (Njo * (CMat::Identity(3, 3) - Noo).inverse() * Noj)(0, 0));
      EXPECT_LT(std::abs(r.output_loops[static_cast<size_t>(j)].response[idx] - direct), 1e-7 * std::abs(direct))
          << w << " " << j;
    }
  }
}

}  // namespace
}  // namespace flexarm
