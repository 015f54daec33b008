// Subspace and modal output-error identification: known answers on simulated modal systems, and the
// DaISy robot-arm protocol (estimate 1-512, validate 513-1024 with the validation x0 fitted).
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <random>

#include <Eigen/Eigenvalues>

#include "flexarm/identification/modal_fit.hpp"
#include "flexarm/simulation/controller.hpp"
#include "flexarm/core/error.hpp"
#include "flexarm/identification/modal_job.hpp"
#include "flexarm/io/csv.hpp"
#include "flexarm/schema/problem.hpp"
#include "flexarm/model/arm_dynamics.hpp"
#include "flexarm/simulation/simulator.hpp"
#include "test_support.hpp"

namespace flexarm {
namespace {

/// A two-mode SISO system in modal form with known poles (f = 0.05, 0.13 cycles/sample; zeta 0.02, 0.005).
StateSpaceModel known_system(int inputs, int outputs) {
  ModalLayout L{2, inputs, outputs};
  Vec th = Vec::Zero(L.size());
  auto set_mode = [&](int k, double f, double zeta) {
    const double wn = 2 * M_PI * f / std::sqrt(1 - zeta * zeta);  // continuous |s|, T = 1
    const double r = std::exp(-zeta * wn), a = 2 * M_PI * f;
    th(k * L.per_mode()) = std::log(r / (1 - r));
    th(k * L.per_mode() + 1) = std::log((a / M_PI) / (1 - a / M_PI));
  };
  set_mode(0, 0.05, 0.02);
  set_mode(1, 0.13, 0.005);
  std::mt19937 g(5);
  std::normal_distribution<double> d;
  for (int k = 0; k < 2; ++k)
    for (int i = 2; i < L.per_mode(); ++i) th(k * L.per_mode() + i) = 0.5 * d(g);
  for (int i = L.d_offset(); i < L.size(); ++i) th(i) = 0.1 * d(g);
  return modal_to_state_space(L, th);
}

Mat random_input(int N, int m, unsigned seed) {
  std::mt19937 g(seed);
  std::normal_distribution<double> d;
  return Mat::NullaryExpr(N, m, [&] { return d(g); });
}

std::vector<double> sorted_angles(const Mat& A) {
  std::vector<double> a;
  const Eigen::EigenSolver<Mat> es(A, false);
  for (const auto& l : es.eigenvalues())
    if (l.imag() > 0) a.push_back(std::arg(l));
  std::sort(a.begin(), a.end());
  return a;
}

TEST(Identification, SubspaceRecoversTheModesOfNoiseFreeData) {
  const StateSpaceModel sys = known_system(1, 1);
  const Mat u = random_input(600, 1, 1);
  const Mat y = simulate(sys, u);
  const auto sub = po_moesp(u, y, 4, 10);
  // Order report: four singular values, then a drop by many orders of magnitude.
  EXPECT_GT(sub.singular_values(3) / sub.singular_values(4), 1e8);
  const auto a = sorted_angles(sys.A), b = sorted_angles(sub.model.A);
  ASSERT_EQ(b.size(), 2u);
  for (size_t k = 0; k < 2; ++k) EXPECT_NEAR(a[k], b[k], 1e-9);
  EXPECT_GT(fit_percent(y, simulate(sub.model, u))(0), 100 - 1e-6);
}

TEST(Identification, ModalOutputErrorReachesTheTrueParametersAndIsStableByConstruction) {
  for (const auto& [m, p] : {std::pair{1, 1}, std::pair{2, 2}}) {
    SCOPED_TRACE(m * 10 + p);
    const ModalLayout L{2, m, p};
    const StateSpaceModel sys = known_system(m, p);
    const Mat u = random_input(500, m, 2);
    const Mat y = simulate(sys, u);
    // Start away from the subspace answer (perturbed), to exercise the nonlinear fit.
    std::vector<std::string> notes;
    Vec th0 = state_space_to_modal(L, po_moesp(u, y, 4, 10).model, notes);
    th0 += 0.02 * Vec::Ones(L.size());
    const auto fit = fit_modal_output_error(L, u, y, th0);
    EXPECT_TRUE(fit.converged) << fit.message;
    const StateSpaceModel est = modal_to_state_space(L, fit.theta);
    EXPECT_GT(fit_percent(y, simulate(est, u)).minCoeff(), 100 - 1e-6);
    EXPECT_NEAR(modal_frequency(fit.theta, L, 0), 0.05, 1e-9);
    EXPECT_NEAR(modal_frequency(fit.theta, L, 1), 0.13, 1e-9);
    EXPECT_NEAR(modal_damping(fit.theta, L, 0), 0.02, 1e-8);
    EXPECT_NEAR(modal_damping(fit.theta, L, 1), 0.005, 1e-8);
    // Stable by construction: every pole inside the unit circle whatever the parameters.
    Vec wild = fit.theta;
    for (int k = 0; k < 2; ++k) wild(k * L.per_mode()) = k ? 40.0 : -800.0;  // r -> 1 and r -> 0
    const Eigen::EigenSolver<Mat> es(modal_to_state_space(L, wild).A, false);
    EXPECT_LT(es.eigenvalues().cwiseAbs().maxCoeff(), 1.0);
    EXPECT_TRUE(fit_modal_output_error(L, u, y, wild).theta.allFinite());  // no NaN from the extreme start
  }
}

// A simulated arm (the paper's plant, modal damping 0.02, joints free) driven by a random-phase
// multisine (1-90 Hz) on both joints, logged at 200 Hz; the four modal deflections identified from the
// torques with 5 % and 1 % output noise (of each output's standard deviation). Known answer: the flexible modes of the arm linearised at the run's mean
// elbow angle (the rigid modes cancel from torque to deflection). Goals of the issue: frequencies
// within 0.5 %, damping within 10 % at 5 % noise.
TEST(Identification, ModalFitOfASimulatedArmRecoversItsLinearisedModes) {
  Problem p = load_problem(std::string(FLEXARM_SOURCE_DIR) + "/problems/paper.yaml");
  p.plant.damping.modal_zeta = 0.02;
  const ArmModel model(p.plant);
  const double dt = 0.005, T = 10.0;
  std::mt19937 g(7);
  std::uniform_real_distribution<double> phase(0, 2 * M_PI);
  std::vector<double> freqs;
  for (double f = 1.0; f <= 90.0; f += 1.0) freqs.push_back(f);
  std::vector<std::vector<double>> ph(2);
  for (auto& v : ph)
    for (size_t i = 0; i < freqs.size(); ++i) v.push_back(phase(g));
  std::vector<double> times;
  std::vector<Vec2> torques;
  for (int k = 0; k * dt < T; ++k) {
    Vec2 tau = Vec2::Zero();
    for (int j = 0; j < 2; ++j)
      for (size_t i = 0; i < freqs.size(); ++i) tau(j) += 0.001 * std::sin(2 * M_PI * freqs[i] * k * dt + ph[j][i]);
    times.push_back(k * dt);
    torques.push_back(tau);
  }
  TorqueProfile ctl(times, torques);
  SimulationSetup s;
  s.options = p.simulation;
  s.options.t_end = T;
  s.options.control_period = dt;
  s.options.output_period = dt;
  s.payload = PayloadSchedule(p.plant.payload, {});
  const auto res = simulate(model, s, ctl);
  ASSERT_TRUE(res.ok()) << res.message;
  const auto& log = res.log;
  const auto col = [&](const char* c) {
    Vec v(static_cast<Eigen::Index>(log.rows.size()));
    for (size_t i = 0; i < log.rows.size(); ++i) v(static_cast<Eigen::Index>(i)) = log.rows[i][static_cast<size_t>(log.column(c))];
    return v;
  };
  const double theta2 = col("theta2").mean();
  std::printf("elbow angle over the run: mean %.4f rad, range %.4f\n", theta2, col("theta2").maxCoeff() - col("theta2").minCoeff());
  Vec q = Vec::Zero(model.nq());
  q(1) = theta2;
  const auto lin = linearize(model, model.nominal_inertia(), q, Vec::Zero(model.nq()), Vec2::Zero());
  const Eigen::EigenSolver<Mat> es(lin.A, false);
  std::vector<std::pair<double, double>> truth;  // (f [Hz], zeta)
  for (const auto& l : es.eigenvalues())
    if (l.imag() > 1e-6) truth.emplace_back(l.imag() / (2 * M_PI), -l.real() / std::abs(l));
  std::sort(truth.begin(), truth.end());
  ASSERT_EQ(truth.size(), 4u);
  ModalJob job;
  job.u.resize(static_cast<Eigen::Index>(log.rows.size()), 2);
  job.u << col("tau1"), col("tau2");
  Mat y(job.u.rows(), 4);
  y << col("delta1_1"), col("delta1_2"), col("delta2_1"), col("delta2_2");
  job.inputs = {"tau1", "tau2"};
  job.outputs = {"delta1_1", "delta1_2", "delta2_1", "delta2_2"};
  job.modes = 4;
  job.sample_time = dt;
  for (const double noise : {0.05, 0.01}) {
    SCOPED_TRACE(noise);
    std::normal_distribution<double> d;
    job.y = y;
    for (Eigen::Index j = 0; j < y.cols(); ++j) {
      const double sd = std::sqrt((y.col(j).array() - y.col(j).mean()).square().mean());
      for (Eigen::Index t = 0; t < y.rows(); ++t) job.y(t, j) += noise * sd * d(g);
    }
    const auto rep = run_modal_identification(job);
    EXPECT_TRUE(rep.ok()) << to_string(rep.status) << " " << rep.message;
    for (size_t k = 0; k < 4; ++k) {
      std::printf("noise %.0f %%: mode %zu f %.4f Hz (true %.4f), zeta %.4f (true %.4f), sigma f %.2g zeta %.2g\n",
                  100 * noise, k + 1, rep.modes[k].frequency, truth[k].first, rep.modes[k].damping, truth[k].second,
                  rep.modes[k].frequency_sigma, rep.modes[k].damping_sigma);
      EXPECT_NEAR(rep.modes[k].frequency, truth[k].first, 0.005 * truth[k].first) << k;
      EXPECT_NEAR(rep.modes[k].damping, truth[k].second, 0.1 * truth[k].second) << k;
      // The noise is white and Gaussian, so the formal sigma should cover the error (4 sigma: the elbow
      // drifts by 0.09 rad, a small model error the linear model does not have).
      EXPECT_LE(std::abs(rep.modes[k].frequency - truth[k].first), 4 * rep.modes[k].frequency_sigma) << k;
      EXPECT_LE(std::abs(rep.modes[k].damping - truth[k].second), 4 * rep.modes[k].damping_sigma) << k;
    }
  }
}

// A record with a corrupted stretch (a sensor dropout: the output stuck at zero for 60 samples in the
// estimation part): fitted whole, the model is wrong; with the stretch cut out (two pieces, each its
// own initial state, nothing joined) the known system is recovered exactly.
TEST(Identification, SegmentsCutOutABadStretchWithoutJoiningAcrossIt) {
  const StateSpaceModel sys = known_system(1, 1);
  const Mat u = random_input(1200, 1, 3);
  Mat y = simulate(sys, u);
  y.middleRows(200, 60).setZero();
  ModalJob job;
  job.u = u;
  job.y = y;
  job.inputs = {"u"};
  job.outputs = {"y"};
  job.modes = 2;
  const auto whole = run_modal_identification(job);
  job.segments = {{0, 200}, {260, 1200}};
  const auto cut = run_modal_identification(job);
  ASSERT_TRUE(cut.ok()) << to_string(cut.status) << " " << cut.message;
  EXPECT_EQ(cut.estimation_pieces, 2);
  EXPECT_EQ(cut.n_estimation + cut.n_validation, 1140);
  EXPECT_NEAR(cut.modes[0].frequency, 0.05, 1e-8);
  EXPECT_NEAR(cut.modes[1].frequency, 0.13, 1e-8);
  EXPECT_NEAR(cut.modes[0].damping, 0.02, 1e-7);
  EXPECT_GT(cut.fit_validation(0), 100 - 1e-5);
  EXPECT_LT(whole.fit_validation(0), 99.0);  // the dropout spoils the whole-record fit
  // Overlapping or out-of-range segments are refused.
  job.segments = {{0, 300}, {260, 1200}};
  EXPECT_THROW(run_modal_identification(job), InputError);
  job.segments = {{0, 1300}};
  EXPECT_THROW(run_modal_identification(job), InputError);
}

// An input that never moves (u2 = 0): its residues and feed-through are not determined by the data.
// The fit still runs, but no covariance is claimed and the note names the undetermined parameters.
TEST(Identification, ADeadInputIsReportedAsNotIdentifiable) {
  const ModalLayout L{2, 2, 1};
  const StateSpaceModel sys = known_system(2, 1);
  Mat u = random_input(400, 2, 4);
  u.col(1).setZero();
  const Mat y = simulate(sys, u);
  std::vector<std::string> notes;
  const auto fit = fit_modal_output_error(L, u, y, state_space_to_modal(L, po_moesp(u, y, 4, 10).model, notes));
  EXPECT_EQ(fit.covariance.size(), 0);
  EXPECT_NE(fit.covariance_note.find("not identifiable"), std::string::npos) << fit.covariance_note;
  // Every parameter of input 2 (index 1) is a B column or D entry; the named combination is made of them.
  EXPECT_TRUE(fit.covariance_note.find("][1]") != std::string::npos) << fit.covariance_note;
  EXPECT_NEAR(modal_frequency(fit.theta, L, 1), 0.13, 1e-8);  // what the data do determine is still right
}

TEST(Identification, DaisyRobotArmOrderFourMeetsTheGoal) {
  const auto f = testing::shared_data() / "daisy_robot_arm" / "robot_arm.dat";
  FLEXARM_REQUIRE_DATA(f);
  const Mat data = read_whitespace_columns(f.string(), {"u", "y"});
  ASSERT_EQ(data.rows(), 1024);
  const Mat ue = data.topRows(512).leftCols(1), ye = data.topRows(512).rightCols(1);
  const Mat uv = data.bottomRows(512).leftCols(1), yv = data.bottomRows(512).rightCols(1);
  const auto t0 = std::chrono::steady_clock::now();
  const auto sub = po_moesp(ue, ye, 4, 20);
  const ModalLayout L{2, 1, 1};
  std::vector<std::string> notes;
  const Vec th0 = state_space_to_modal(L, sub.model, notes);
  const auto fit = fit_modal_output_error(L, ue, ye, th0);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  StateSpaceModel val = modal_to_state_space(L, fit.theta);
  val.x0 = fit_initial_state(val, uv, yv);
  const Mat yh = simulate(val, uv);
  const double fitp = fit_percent(yv, yh)(0), vaf = vaf_percent(yv, yh)(0);
  StateSpaceModel sv = sub.model;
  sv.x0 = fit_initial_state(sv, uv, yv);
  std::printf("singular values: %.4g %.4g %.4g %.4g | %.4g\n", sub.singular_values(0), sub.singular_values(1),
              sub.singular_values(2), sub.singular_values(3), sub.singular_values(4));
  std::printf("subspace: validation FIT %.2f %%; modal OE: FIT %.2f %%, VAF %.3f %%, f = %.4f / %.4f, zeta = %.4f / "
              "%.4f, %d iterations, %.3f s\n",
              fit_percent(yv, simulate(sv, uv))(0), fitp, vaf, modal_frequency(fit.theta, L, 0),
              modal_frequency(fit.theta, L, 1), modal_damping(fit.theta, L, 0), modal_damping(fit.theta, L, 1),
              fit.iterations, seconds);
  // The output-error optimum of this model class on samples 1-512 is unique (200 random starts, all
  // that converge land on it) and reproduces the reference's modal OE result, 96.44 %: above
  // PO-MOESP (96.39) and SLICOT's n4sid (95.98). The 96.5 % is not reachable by this criterion
  // (docs/IDENTIFICATION.md).
  EXPECT_GE(fitp, 96.43);
  EXPECT_GE(vaf, 99.8);
  EXPECT_NEAR(modal_frequency(fit.theta, L, 0), 0.0582, 5e-4);
  EXPECT_NEAR(modal_frequency(fit.theta, L, 1), 0.1267, 5e-4);
  EXPECT_NEAR(modal_damping(fit.theta, L, 1), 0.0046, 1e-3);
}

}  // namespace
}  // namespace flexarm
