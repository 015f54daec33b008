// Grey-box identification of the arm's physical parameters (issue #6): the templated dynamics against
// the simulator's, the exactness of the parameterisation (EI scales K only; B affine in the payload),
// and recovery of known parameters from simulated, noisy records.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include <ceres/jet.h>
#include <fmt/format.h>

#include "flexarm/core/error.hpp"
#include "flexarm/identification/greybox_fit.hpp"
#include "flexarm/identification/greybox_job.hpp"
#include "flexarm/io/csv.hpp"
#include "flexarm/schema/problem_keys.hpp"
#include "flexarm/model/arm_dynamics.hpp"
#include "flexarm/simulation/simulator.hpp"

#include "test_support.hpp"
#include "simulated_record.hpp"

namespace flexarm {
namespace {

const std::string kPaper = std::string(FLEXARM_SOURCE_DIR) + "/problems/paper.yaml";

TEST(GreyBoxModel, TemplatedDynamicsAgreeWithTheSimulatorsAtAnyPayload) {
  const Problem p = with_problem_values(load_problem(kPaper), {{"plant.damping.modal_zeta", 0.02},
                                                               {"plant.damping.joint_viscous[1]", 0.003}});
  const GreyBoxModel gm(p.plant, {"plant.payload.mass", "plant.payload.inertia", "plant.links[1].EI"});
  const ArmModel& model = gm.nominal_model();
  std::mt19937_64 rng(3);
  std::normal_distribution<double> N(0.0, 1.0);
  ArmWorkspace ws(model);
  for (int trial = 0; trial < 5; ++trial) {
    const int n = model.nq();
    Vec x(2 * n);
    for (int i = 0; i < 2 * n; ++i) x(i) = (i % n < 2 ? 1.0 : 1e-3) * N(rng);
    const Vec2 tau(N(rng), 0.1 * N(rng));
    const PayloadParams pay{0.157 + 0.3 * trial, 1e-4 * trial};
    const Vec values = (Vec(3) << pay.mass, pay.inertia, p.plant.links[1].EI).finished();
    Vec xdot;
    ASSERT_TRUE(gm.derivative(values.data(), Vec(x), tau, xdot));
    ASSERT_TRUE(forward_dynamics(model, model.inertia_terms(pay), x.head(n), x.tail(n), tau, ws));
    FLEXARM_EXPECT_MATRIX_NEAR(xdot.tail(n), ws.qdd, 1e-10 * ws.qdd.norm()) << "trial " << trial;
    EXPECT_EQ(xdot.head(n), x.tail(n));
  }
}

// The fit's analytic derivatives (the simulator's state Jacobian and ∂f/∂p from the unit tip-body
// sets) against forward-mode Jets through the templated right-hand side: two independent routes to
// ∂f/∂x and ∂f/∂p, for every kind of parameter at once.
TEST(GreyBoxModel, AnalyticJacobiansEqualTheJetsOfTheTemplatedModel) {
  const Problem p = with_problem_values(load_problem(kPaper), {{"plant.damping.modal_zeta", 0.02},
                                                               {"plant.damping.joint_viscous[1]", 0.003}});
  const std::vector<std::string> keys = {"plant.links[0].EI", "plant.links[1].EI", "plant.damping.modal_zeta",
                                         "plant.damping.joint_viscous[0]", "plant.payload.mass", "plant.payload.inertia"};
  const GreyBoxModel gm(p.plant, keys);
  const int nx = gm.nx(), np = gm.np(), n = gm.nq();
  using J = ceres::Jet<double, 32>;
  std::mt19937_64 rng(8);
  std::normal_distribution<double> N(0.0, 1.0);
  GreyBoxModel::Workspace ws(gm);
  for (int trial = 0; trial < 4; ++trial) {
    Vec x(nx);
    for (int i = 0; i < nx; ++i) x(i) = (i % n < 2 ? 1.0 : 1e-3) * N(rng);
    const Vec2 tau(N(rng), 0.1 * N(rng));
    Vec v = gm.nominal_values();
    v(0) *= 1.2;
    v(1) *= 0.8;
    v(2) = 0.03;
    v(3) = 0.01;
    v(4) = 0.2 + 0.1 * trial;
    v(5) = 1e-3 * trial;
    std::vector<J> pj(static_cast<size_t>(np));
    for (int i = 0; i < np; ++i) pj[static_cast<size_t>(i)] = J(v(i), i);
    VecT<J> xj(nx), fj;
    for (int i = 0; i < nx; ++i) xj(i) = J(x(i), np + i);
    ASSERT_TRUE(gm.derivative(pj.data(), xj, tau, fj));
    Mat A_jet(nx, nx), F_jet(nx, np);
    Vec f_jet(nx);
    for (int r = 0; r < nx; ++r) {
      f_jet(r) = fj(r).a;
      for (int i = 0; i < np; ++i) F_jet(r, i) = fj(r).v(i);
      for (int i = 0; i < nx; ++i) A_jet(r, i) = fj(r).v(np + i);
    }
    Vec f;
    Mat A, F;
    ASSERT_TRUE(gm.jacobians(gm.point(v.data()), x, tau, ws, f, &A, &F));
    FLEXARM_EXPECT_MATRIX_NEAR(f, f_jet, 1e-10 * f_jet.norm()) << "trial " << trial;
    FLEXARM_EXPECT_MATRIX_NEAR(A, A_jet, 1e-9 * A_jet.norm()) << "trial " << trial;
    for (int i = 0; i < np; ++i)
      FLEXARM_EXPECT_MATRIX_NEAR(F.col(i), F_jet.col(i), 1e-9 * F_jet.col(i).norm() + 1e-300) << keys[static_cast<size_t>(i)];
  }
}

TEST(GreyBoxModel, EIScalesOnlyTheStiffnessAndDamping) {
  // The clamped-mass mode shapes depend on the mass ratios, not on EI: the model rebuilt at 1.3 EI
  // must equal the grey-box model evaluated at 1.3 EI.
  const Problem p = with_problem_values(load_problem(kPaper), {{"plant.damping.modal_zeta", 0.02}});
  const GreyBoxModel gm(p.plant, {"plant.links[0].EI", "plant.links[1].EI"});
  const double e1 = 1.3 * p.plant.links[0].EI, e2 = 0.7 * p.plant.links[1].EI;
  const ArmModel stiff(with_problem_values(p, {{"plant.links[0].EI", e1}, {"plant.links[1].EI", e2}}).plant);
  FLEXARM_EXPECT_MATRIX_NEAR(stiff.modes(0).phi_tip, gm.nominal_model().modes(0).phi_tip, 1e-12);
  const int n = stiff.nq();
  Vec x = Vec::LinSpaced(2 * n, -0.3, 0.4);
  x.segment(2, n - 2) *= 1e-3;
  const Vec2 tau(0.2, -0.05);
  const Vec values = (Vec(2) << e1, e2).finished();
  Vec xdot;
  ASSERT_TRUE(gm.derivative(values.data(), x, tau, xdot));
  ArmWorkspace ws(stiff);
  ASSERT_TRUE(forward_dynamics(stiff, stiff.nominal_inertia(), x.head(n), x.tail(n), tau, ws));
  FLEXARM_EXPECT_MATRIX_NEAR(xdot.tail(n), ws.qdd, 1e-10 * ws.qdd.norm());
}


// A model rebuilt at an estimate (the mode-basis refits) keeps the user's box: the bounds and scales of
// the model it is given, not the ones around its own (new) nominal values; another key list is a bug.
TEST(GreyBoxModel, ARebuiltModelKeepsTheUsersBox) {
  const Problem p = load_problem(kPaper);
  const std::vector<std::string> keys = {"plant.links[0].EI", "plant.payload.mass"};
  const GreyBoxModel user(p.plant, keys);
  const Problem moved = with_problem_values(p, {{"plant.links[0].EI", 5.0}, {"plant.payload.mass", 0.4}});
  const GreyBoxModel own(moved.plant, keys), boxed(moved.plant, keys, user.parameters());
  EXPECT_DOUBLE_EQ(own.parameters()[0].upper, 50.0);  // 10 x its nominal
  EXPECT_DOUBLE_EQ(own.parameters()[1].upper, 4.0);
  for (size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(boxed.parameters()[i].lower, user.parameters()[i].lower);
    EXPECT_EQ(boxed.parameters()[i].upper, user.parameters()[i].upper);
    EXPECT_EQ(boxed.parameters()[i].scale, user.parameters()[i].scale);
    EXPECT_EQ(boxed.parameters()[i].nominal, own.parameters()[i].nominal);  // the start is the estimate
  }
  EXPECT_THROW(GreyBoxModel(moved.plant, {"plant.payload.mass", "plant.links[0].EI"}, user.parameters()), InternalError);
}

TEST(GreyBoxFit, RecoversStiffnessDampingAndPayloadFromANoisyRecord) {
  const Problem nominal = with_problem_values(load_problem(kPaper), {{"plant.damping.modal_zeta", 0.01}});
  Problem truth = with_problem_values(nominal, {{"plant.links[0].EI", 1.1 * nominal.plant.links[0].EI},
                                                {"plant.links[1].EI", 0.9 * nominal.plant.links[1].EI},
                                                {"plant.damping.modal_zeta", 0.02}});
  truth.payload_schedule = {{0.0, {0.357, 0.0}}};  // the tip body, mode shapes of the nominal 0.157 kg
  const std::vector<std::string> keys = {"plant.links[0].EI", "plant.links[1].EI", "plant.damping.modal_zeta",
                                         "plant.payload.mass"};
  const Vec true_values = (Vec(4) << truth.plant.links[0].EI, truth.plant.links[1].EI, 0.02, 0.357).finished();
  const GreyBoxModel gm(nominal.plant, keys);
  for (const double noise : {0.01, 0.05}) {
    SCOPED_TRACE(::testing::Message() << "noise " << noise);
    const GreyBoxData d = testing::simulated_record(truth, noise, 11);
    GreyBoxFitOptions opt;
    opt.threads = 2;
    const GreyBoxFit f = fit_greybox(gm, d, gm.nominal_values(), opt);
    ASSERT_TRUE(f.converged) << f.message;
    // The scaled residual is the noise that was added (outputs divided by their standard deviation).
    EXPECT_NEAR(f.residual_sigma, noise, 0.15 * noise);
    // Link 2's frequency fixes EI2 over its mass: EI2 and the payload are the worst-determined pair.
    ASSERT_FALSE(f.weak_directions.empty());
    EXPECT_NE(f.weak_directions[0].find("plant.links[1].EI"), std::string::npos) << f.weak_directions[0];
    EXPECT_NE(f.weak_directions[0].find("plant.payload.mass"), std::string::npos) << f.weak_directions[0];
    EXPECT_GT(f.correlation(1, 3), 0.5);
    for (int i = 0; i < 4; ++i) {
      EXPECT_LE(std::abs(f.values(i) - true_values(i)), 3 * f.sigma(i)) << keys[static_cast<size_t>(i)];
    }
    // Clamped–mass frequencies scale with sqrt(EI): within 0.5 %; damping within 10 %.
    for (int i = 0; i < 2; ++i) EXPECT_NEAR(std::sqrt(f.values(i) / true_values(i)), 1.0, 5e-3);
    EXPECT_NEAR(f.values(2), 0.02, 0.002);
  }
}

TEST(GreyBoxFit, AParameterTheDataCannotSeeIsNamedAndGetsNoCovariance) {
  // Link 1 rigid (no modes): its EI does not enter the model at all.
  const Problem p = with_problem_values(load_problem(kPaper), {{"plant.links[0].modes", 0}});
  const GreyBoxModel gm(p.plant, {"plant.links[0].EI", "plant.links[1].EI"});
  GreyBoxData d = testing::simulated_record(p, 0.01, 4);
  d.y = d.y(Eigen::all, std::vector<int>{0, 1, 3}).eval();  // the rigid link's tip deflection is 0: dropped
  d.outputs = {"theta1", "theta2", "tip_defl2"};
  GreyBoxFitOptions opt;
  opt.threads = 2;
  const GreyBoxFit f = fit_greybox(gm, d, gm.nominal_values(), opt);
  EXPECT_FALSE(f.sigma.allFinite());
  EXPECT_NE(f.covariance_note.find("rank deficient"), std::string::npos) << f.covariance_note;
  ASSERT_FALSE(f.weak_directions.empty());
  EXPECT_NE(f.weak_directions[0].find("plant.links[0].EI (scaled singular value"), std::string::npos) << f.weak_directions[0];
  EXPECT_NE(f.weak_directions[0].find("not identifiable"), std::string::npos) << f.weak_directions[0];
}

// The Schur solvers reach the dense QR fit's optimum (the same normal equations, the segment states
// eliminated), and an unknown solver name is refused.
TEST(GreyBoxFit, SchurSolversReachTheDenseOptimum) {
  const Problem p = with_problem_values(load_problem(kPaper), {{"plant.links[0].modes", 0}, {"plant.damping.modal_zeta", 0.01}});
  const GreyBoxModel gm(p.plant, {"plant.links[1].EI"});
  GreyBoxData d = testing::simulated_record(with_problem_values(p, {{"plant.links[1].EI", 0.5}}), 0.01, 4);
  d.y = d.y(Eigen::all, std::vector<int>{0, 1, 3}).eval();
  d.outputs = {"theta1", "theta2", "tip_defl2"};
  GreyBoxFitOptions opt;
  opt.threads = 2;
  opt.linear_solver = "dense_qr";
  const GreyBoxFit qr = fit_greybox(gm, d, gm.nominal_values(), opt);
  ASSERT_TRUE(qr.converged) << qr.message;
  for (const char* solver : {"dense_schur", "sparse_schur"}) {
    opt.linear_solver = solver;
    const GreyBoxFit f = fit_greybox(gm, d, gm.nominal_values(), opt);
    EXPECT_TRUE(f.converged) << solver << ": " << f.message;
    EXPECT_NEAR(f.values(0), qr.values(0), 1e-8 * qr.values(0)) << solver;
  }
  opt.linear_solver = "cholesky_please";
  EXPECT_THROW(fit_greybox(gm, d, gm.nominal_values(), opt), InputError);
}

// The analytic sensitivities through RK4 and Jets through the templated model are the same Jacobian:
// the same fit, iteration for iteration, on a record with a payload, EI and damping estimated.
TEST(GreyBoxFit, AnalyticAndJetDerivativesGiveTheSameFit) {
  const Problem p = with_problem_values(load_problem(kPaper), {{"plant.links[0].modes", 1}, {"plant.links[1].modes", 1},
                                                               {"plant.damping.modal_zeta", 0.01}});
  const GreyBoxModel gm(p.plant, {"plant.links[1].EI", "plant.damping.modal_zeta", "plant.payload.mass"});
  Problem truth = with_problem_values(p, {{"plant.links[1].EI", 0.5}, {"plant.damping.modal_zeta", 0.02}});
  truth.plant.payload.mass = 0.3;
  GreyBoxData d = testing::simulated_record(truth, 0.01, 4);
  d.u = d.u.topRows(300).eval();
  d.y = d.y.topRows(300).eval();
  GreyBoxFitOptions opt;
  opt.threads = 2;
  const GreyBoxFit analytic = fit_greybox(gm, d, gm.nominal_values(), opt);
  opt.derivatives = "jets";
  const GreyBoxFit jets = fit_greybox(gm, d, gm.nominal_values(), opt);
  ASSERT_TRUE(analytic.converged) << analytic.message;
  EXPECT_EQ(analytic.iterations, jets.iterations);
  FLEXARM_EXPECT_MATRIX_NEAR(analytic.values, jets.values, 1e-9 * jets.values.norm());
  FLEXARM_EXPECT_MATRIX_NEAR(analytic.sigma, jets.sigma, 1e-6 * jets.sigma.norm());
  opt.derivatives = "finite_differences";
  EXPECT_THROW(fit_greybox(gm, d, gm.nominal_values(), opt), InputError);
}

// Issue #15's acceptance: on 3 s records at 1 ms of the paper's arm (random torque steps) and of the
// De Luca-Siciliano arm (the bang-bang torques of problems/torques), simulated by CVODE and logged as
// flexarm simulate logs them, EI1, EI2 and the payload come back from a start 30 % off in each, with
// the default options of the job: within 3 sigma always, and within 3 % at 1 % noise; the status ok.
struct AccuracyCase {
  const char* name;
  const char* problem;
  bool deluca;
  double noise;
  double payload;  ///< the truth's tip mass (EI as in the problem)
  double off[3];   ///< start = truth x off
};

void PrintTo(const AccuracyCase& c, std::ostream* os) { *os << c.name; }

class GreyBoxAccuracy : public ::testing::TestWithParam<AccuracyCase> {};

TEST_P(GreyBoxAccuracy, RecoversBothStiffnessesAndThePayloadFromAStartThirtyPercentOff) {
  const AccuracyCase& c = GetParam();
  Problem truth = with_problem_values(load_problem(std::string(FLEXARM_SOURCE_DIR) + c.problem), {{"plant.payload.mass", c.payload}});
  truth.payload_schedule.clear();
  std::mt19937_64 rng(c.deluca ? 21 : 22);
  TorqueProfile profile = c.deluca ? testing::torque_file(std::string(FLEXARM_SOURCE_DIR) + "/problems/torques/deluca_bang_bang.csv")
                                   : testing::random_torque_steps(rng, 60, 0.05);
  const GreyBoxData d = testing::simulated_record(truth, profile, 3.0, 0.001, c.noise, rng);
  const std::vector<std::string> keys = {"plant.links[0].EI", "plant.links[1].EI", "plant.payload.mass"};
  const Vec true_values = (Vec(3) << truth.plant.links[0].EI, truth.plant.links[1].EI, c.payload).finished();
  GreyBoxJob job;
  job.plant = with_problem_values(truth, {{keys[0], c.off[0] * true_values(0)}, {keys[1], c.off[1] * true_values(1)},
                                            {keys[2], c.off[2] * true_values(2)}}).plant;
  job.keys = keys;
  job.u = d.u;
  job.y = d.y;
  job.outputs = d.outputs;
  job.dt = d.dt;
  job.threads = 2;
  const GreyBoxReport r = run_greybox_identification(job);
  EXPECT_EQ(r.status, IdentifyStatus::kOk) << r.message;
  std::string line = fmt::format("{:<16} {:>5.1f} % noise:", c.name, 100 * c.noise);
  for (int i = 0; i < 3; ++i) {
    const double v = r.fit.values(i), s = r.fit.sigma(i), t = true_values(i);
    line += fmt::format("  {} {:+.3f} % ({:+.2f} sigma)", i == 2 ? "payload" : i == 0 ? "EI1" : "EI2", 100 * (v / t - 1), (v - t) / s);
    EXPECT_LE(std::abs(v - t), 3 * s) << keys[static_cast<size_t>(i)] << " = " << v << " +- " << s << ", truth " << t;
    if (c.noise <= 0.01) {
      EXPECT_LE(std::abs(v / t - 1), 0.03) << keys[static_cast<size_t>(i)];
    }
  }
  std::cout << line << fmt::format("; {} of {} starts agree; {:.1f} s\n", r.best_starts.size(), r.starts.size(), r.time_s);
}

INSTANTIATE_TEST_SUITE_P(
    Issue15, GreyBoxAccuracy,
    ::testing::Values(AccuracyCase{"paper_1pct", "/problems/paper.yaml", false, 0.01, 0.3, {1.3, 0.7, 1.3}},
                      AccuracyCase{"paper_5pct", "/problems/paper.yaml", false, 0.05, 0.3, {0.7, 1.3, 0.7}},
                      AccuracyCase{"deluca_1pct", "/problems/deluca_siciliano.yaml", true, 0.01, 0.1, {0.7, 1.3, 0.7}},
                      AccuracyCase{"deluca_5pct", "/problems/deluca_siciliano.yaml", true, 0.05, 0.1, {1.3, 0.7, 1.3}}),
    [](const ::testing::TestParamInfo<AccuracyCase>& i) { return std::string(i.param.name); });

// The acceptance checks of a grey-box report, each provoked alone on a report built by hand (the fit
// itself is tested above): an ok report has no reason; a value at a bound, halves apart by more than
// 3 of their own sigma, a start of equal cost elsewhere, a held-out FIT below 50 % each name their
// parameter or output; the status is the first reason.
TEST(GreyBoxAcceptance, EachCheckIsProvokedAloneAndNamesWhatFailed) {
  const Problem p = load_problem(kPaper);
  const GreyBoxModel gm(p.plant, {"plant.links[0].EI", "plant.payload.mass"});
  const std::vector<std::string> keys = {"plant.links[0].EI", "plant.payload.mass"};
  GreyBoxReport ok;
  ok.fit.converged = true;
  ok.fit.values = Eigen::Vector2d(2.9, 0.3);
  ok.fit.sigma = Eigen::Vector2d(0.01, 0.01);
  ok.fit.cost = 1.0;
  GreyBoxFit half = ok.fit;
  half.sigma = Eigen::Vector2d(0.02, 0.02);
  ok.halves = {half, half};
  ok.halves[1].values(0) += 0.05;  // 0.05 / (0.02 sqrt 2) = 1.8 sigma: consistent
  ok.starts = {{gm.nominal_values(), ok.fit.values, 1.0, true, 10}, {gm.nominal_values(), Eigen::Vector2d(2.9, 0.5), 5.0, true, 10}};
  ok.fit_validation = Eigen::Vector2d(95, 80);
  const IdentifyAcceptance a;
  EXPECT_TRUE(greybox_reasons(ok, keys, gm.parameters(), a).empty());

  auto only = [&](const GreyBoxReport& r, IdentifyStatus s, const std::string& words) {
    const auto why = greybox_reasons(r, keys, gm.parameters(), a);
    ASSERT_EQ(why.size(), 1u) << (why.empty() ? "none" : why[0].message);
    EXPECT_EQ(why[0].status, s) << why[0].message;
    EXPECT_NE(why[0].message.find(words), std::string::npos) << why[0].message;
  };
  GreyBoxReport bound = ok;
  bound.fit.values(1) = gm.parameters()[1].upper;  // the payload at max(10 x 0.157, 1) = 1.57 kg
  only(bound, IdentifyStatus::kAtBound, "plant.payload.mass = 1.57 is at its upper bound");
  GreyBoxReport split = ok;
  split.halves[1].values(0) = split.halves[0].values(0) + 0.2;  // 7 sigma
  only(split, IdentifyStatus::kSplitInconsistent, "plant.links[0].EI: the record's halves give 2.9 and 3.1");
  // A noise-free record (issue #31): sigma 1e-11, halves 1e-9 apart (3e-10 of the value) agree; 1e-5 of
  // the value apart they do not, whatever the resolution floor.
  GreyBoxReport clean = ok;
  for (auto& h : clean.halves) h.sigma = Eigen::Vector2d(1e-11, 1e-11);
  clean.halves[0].values(0) = 2.9;
  clean.halves[1].values(0) = 2.9 + 1e-9;
  clean.halves[1].values(1) = clean.halves[0].values(1);
  EXPECT_TRUE(greybox_reasons(clean, keys, gm.parameters(), a).empty()) << greybox_reasons(clean, keys, gm.parameters(), a)[0].message;
  clean.halves[1].values(0) = 2.9 * (1 + 1e-5);
  only(clean, IdentifyStatus::kSplitInconsistent, "a resolution of 1e-06 of the value");
  GreyBoxReport starts = ok;
  starts.starts[1].cost = 1.005;  // within 1 % of the best, 20 sigma away in the payload
  only(starts, IdentifyStatus::kStartsDisagree, "start 1 ends at plant.payload.mass = 0.5");
  GreyBoxReport poor = ok;
  poor.fit_validation(1) = 30.0;
  only(poor, IdentifyStatus::kPoorValidation, "output 2: held-out FIT 30 % is below 50 %");
  // Several at once: all listed, in the status order.
  GreyBoxReport both = poor;
  both.fit.values(0) = gm.parameters()[0].lower;
  const auto why = greybox_reasons(both, keys, gm.parameters(), a);
  ASSERT_EQ(why.size(), 2u);
  EXPECT_EQ(why[0].status, IdentifyStatus::kAtBound);
  EXPECT_EQ(why[1].status, IdentifyStatus::kPoorValidation);
}

}  // namespace
}  // namespace flexarm
