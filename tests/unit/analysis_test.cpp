// Linear analysis against known answers: textbook systems whose poles, zeros, frequency response and
// margins are known in closed form or were computed independently (numpy, polynomial evaluation of the
// transfer function — not a state-space solve; the script's numbers are embedded), and the arm, whose
// collocated transmission zeros are the natural frequencies with the joints locked (an independent
// eigenproblem of the constrained model).
#include "flexarm/analysis/linear_system.hpp"
#include "flexarm/analysis/feedback_loop.hpp"
#include "flexarm/analysis/loop_margins.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include <Eigen/SVD>

#include "flexarm/core/error.hpp"
#include "flexarm/schema/problem.hpp"
#include "flexarm/model/arm_dynamics.hpp"
#include "flexarm/model/arm_model.hpp"
#include "test_support.hpp"

namespace flexarm {
namespace {

StateSpace siso(const Mat& A, const Mat& B, const Mat& C, double T = 0.0) {
  StateSpace s;
  s.A = A;
  s.B = B;
  s.C = C;
  s.D = Mat::Zero(C.rows(), B.cols());
  s.T = T;
  return s;
}

// G(s) = wn^2 / (s^2 + 2 zeta wn s + wn^2): poles at wn with damping zeta, |G(j wn)| = 1/(2 zeta), phase -90 deg.
TEST(LinearSystem, SecondOrderPolesAndResonance) {
  const double wn = 7.0, zeta = 0.05;
  Mat A(2, 2), B(2, 1), C(1, 2);
  A << 0, 1, -wn * wn, -2 * zeta * wn;
  B << 0, 1;
  C << wn * wn, 0;
  const StateSpace g = siso(A, B, C);
  const auto p = poles(g);
  ASSERT_EQ(p.size(), 2u);
  for (const auto& r : p) {
    EXPECT_NEAR(r.freq_hz, wn / (2 * M_PI), 1e-12);
    EXPECT_NEAR(r.damping, zeta, 1e-12);
  }
  const Complex at = frequency_response(g, wn)(0, 0);
  EXPECT_NEAR(std::abs(at), 1 / (2 * zeta), 1e-10);
  EXPECT_NEAR(std::arg(at), -M_PI / 2, 1e-12);
  EXPECT_NEAR(std::abs(frequency_response(g, 1e-6)(0, 0)), 1.0, 1e-10);  // unit DC gain
  // Sampled (exact ZOH of a first-order lag x' = -a x + a u, T): poles at exp(-a T), continuous equivalent -a.
  Mat a1(1, 1), b1(1, 1), c1(1, 1);
  a1 << std::exp(-2.0 * 0.1);
  b1 << 1 - std::exp(-2.0 * 0.1);
  c1 << 1;
  const auto pd = poles(siso(a1, b1, c1, 0.1));
  EXPECT_NEAR(pd[0].s.real(), -2.0, 1e-12);
  EXPECT_NEAR(pd[0].damping, 1.0, 1e-12);
}

// G(s) = (s + 3) / ((s + 1)(s + 2)): one zero at -3; the 2x2 diagonal system of two such has it twice.
TEST(LinearSystem, TransmissionZerosOfKnownSystems) {
  Mat A(2, 2), B(2, 1), C(1, 2);
  A << 0, 1, -2, -3;
  B << 0, 1;
  C << 3, 1;
  const auto z = transmission_zeros(siso(A, B, C));
  ASSERT_EQ(z.size(), 1u);
  EXPECT_NEAR(z[0].real(), -3.0, 1e-10);
  EXPECT_NEAR(z[0].imag(), 0.0, 1e-12);
  // Relative degree 2 (C B = 0): no finite zero.
  C << 1, 0;
  EXPECT_TRUE(transmission_zeros(siso(A, B, C)).empty());
  StateSpace wide = siso(A, Mat::Identity(2, 2), C);
  EXPECT_THROW(transmission_zeros(wide), InputError);
}

// A = diag(-1, -2), B = [1; 0], C = [0 1]: the mode at -2 cannot be moved, the one at -1 cannot be seen.
TEST(LinearSystem, PbhNamesTheUncontrollableAndTheUnobservableMode) {
  Mat A = Mat::Zero(2, 2), B(2, 1), C(1, 2);
  A.diagonal() << -1, -2;
  B << 1, 0;
  C << 0, 1;
  const auto t = pbh_tests(siso(A, B, C));
  ASSERT_EQ(t.size(), 2u);
  for (const auto& x : t) {
    const bool slow = std::abs(x.pole.real() + 1) < 1e-12;
    EXPECT_EQ(x.controllability > kPbhTolerance, slow) << x.pole;
    EXPECT_EQ(x.observability > kPbhTolerance, !slow) << x.pole;
    EXPECT_GT(std::max(x.controllability, x.observability), 0.1);
  }
}

// L(s) = 2 / (s (s + 1)(s + 2)): GM = 3 at sqrt(2) rad/s exactly; PM and the disk margin by numpy
// (the script in docs/ANALYSIS.md: polynomial evaluation on 200 001 log-spaced frequencies, bisection,
// golden section).
TEST(LoopMargins, ThirdOrderLoopAgreesWithTheClosedFormAndNumpy) {
  Mat A(3, 3), B(3, 1), C(1, 3);
  A << 0, 1, 0, 0, 0, 1, 0, -2, -3;
  B << 0, 0, 1;
  C << 2, 0, 0;
  const LoopMargins m = loop_margins(siso(A, B, C));
  EXPECT_TRUE(m.closed_loop_stable);
  ASSERT_TRUE(m.gain_margin && m.phase_margin);
  EXPECT_NEAR(m.gain_margin->margin, 3.0, 1e-9);
  EXPECT_NEAR(m.gain_margin->omega, std::sqrt(2.0), 1e-9);
  EXPECT_NEAR(m.phase_margin->margin, 32.61309704777443, 1e-7);
  EXPECT_NEAR(m.phase_margin->omega, 0.7493682758222624, 1e-9);
  EXPECT_NEAR(m.disk_alpha, 0.5053252362150366, 1e-7);
  EXPECT_NEAR(m.disk_gain_low, 0.5965990930754641, 1e-7);
  EXPECT_NEAR(m.disk_gain_high, 1.676167482664124, 1e-7);
  EXPECT_NEAR(m.disk_phase_deg, 28.359472243203577, 1e-6);
  // Gain 7 > 6 (the Routh limit): unstable, no disk margin.
  const LoopMargins u = loop_margins(siso(A, B, 3.5 * C));
  EXPECT_FALSE(u.closed_loop_stable);
  EXPECT_EQ(u.disk_alpha, 0.0);
  EXPECT_LT(u.gain_margin->margin, 1.0);  // the factor that would restore stability
}

// L(z) = k / (z - 1), T = 1 s (a sampled integrator): the phase crossover is at the Nyquist frequency,
// GM = 2/k; |L| = 1 at theta = 2 asin(k/2) with PM = 90 deg - theta/2; S(-1) gives alpha = 1.2 for k = 1/2.
TEST(LoopMargins, SampledIntegratorHasItsPhaseCrossoverAtNyquist) {
  const double k = 0.5;
  Mat A(1, 1), B(1, 1), C(1, 1);
  A << 1;
  B << 1;
  C << k;
  const LoopMargins m = loop_margins(siso(A, B, C, 1.0));
  EXPECT_TRUE(m.closed_loop_stable);
  ASSERT_TRUE(m.gain_margin && m.phase_margin);
  EXPECT_NEAR(m.gain_margin->margin, 2 / k, 1e-9);
  EXPECT_NEAR(m.gain_margin->omega, M_PI, 1e-12);
  const double theta = 2 * std::asin(k / 2);
  EXPECT_NEAR(m.phase_margin->omega, theta, 1e-9);
  EXPECT_NEAR(m.phase_margin->margin, 90.0 - theta / 2 * 180 / M_PI, 1e-7);
  EXPECT_NEAR(m.disk_alpha, 1.2, 1e-9);
  EXPECT_NEAR(m.disk_gain_low, 0.25, 1e-9);
  EXPECT_NEAR(m.disk_gain_high, 4.0, 1e-9);
}

// The collocated torque -> joint angle system of the arm at rest: its transmission zeros are the natural
// frequencies of the arm with both joints held (locked_joint_frequencies_hz, a separate eigenproblem of
// the stiffness and the deflection block of B(q)), and they interlace with the poles (a collocated,
// undamped, passive system).
TEST(LinearSystem, CollocatedZerosOfTheArmAreItsLockedJointFrequencies) {
  const Problem p = load_problem(std::string(FLEXARM_SOURCE_DIR) + "/problems/paper.yaml");
  const ArmModel model(p.plant);
  const int n = model.nq();
  const Vec q = Vec::Zero(n);
  const auto lin = linearize(model, model.nominal_inertia(), q, q, Vec2::Zero());
  Mat C = Mat::Zero(2, 2 * n);
  C(0, 0) = C(1, 1) = 1;
  const StateSpace sys = siso(lin.A, lin.Bu, C);
  const auto z = roots_of(transmission_zeros(sys), 0);
  const Vec locked = locked_joint_frequencies_hz(model, model.nominal_inertia(), q);
  ASSERT_EQ(z.size(), static_cast<size_t>(2 * locked.size()));
  for (Eigen::Index k = 0; k < locked.size(); ++k)
    for (int c = 0; c < 2; ++c) {
      EXPECT_NEAR(z[static_cast<size_t>(2 * k + c)].freq_hz, locked(k), 1e-8 * locked(k)) << k;
      EXPECT_EQ(z[static_cast<size_t>(2 * k + c)].damping, 0.0);
    }
  // Interlacing on the tau1 -> theta1 pair: between two flexible poles lies a zero.
  const auto pp = poles(sys);
  const auto z11 = roots_of(transmission_zeros(sys.subsystem({0}, {0})), 0);
  std::vector<double> fp, fz;
  for (const auto& r : pp) if (r.freq_hz > 0 && r.s.imag() > 0) fp.push_back(r.freq_hz);
  for (const auto& r : z11) if (r.freq_hz > 0 && r.s.imag() > 0) fz.push_back(r.freq_hz);
  ASSERT_EQ(fz.size(), fp.size());
  for (size_t k = 0; k < fp.size(); ++k) {
    EXPECT_LT(fz[k], fp[k]) << k;  // zero below its pole
    if (k > 0) {
      EXPECT_GT(fz[k], fp[k - 1]) << k;
    }
  }
  // Every mode is controllable from the torques and observable from the joint angles.
  for (const auto& t : pbh_tests(sys)) {
    EXPECT_GT(t.controllability, kPbhTolerance) << t.pole;
    EXPECT_GT(t.observability, kPbhTolerance) << t.pole;
  }
}

/// μ over diagonal complex perturbations directly: max over unitary diagonal Q of ρ(Q M) (equal to μ for
/// complex structures), by a phase grid refined around its best point.
double mu_by_phases(const CMat& M) {
  const auto n = M.rows();
  auto rho = [&](const std::vector<double>& ph) {
    CMat Q = CMat::Identity(n, n);
    for (Eigen::Index i = 1; i < n; ++i) Q(i, i) = std::exp(Complex(0, ph[static_cast<size_t>(i - 1)]));
    return (Q * M).eigenvalues().cwiseAbs().maxCoeff();
  };
  std::vector<double> best(static_cast<size_t>(n - 1), 0.0);
  double best_v = rho(best);
  for (double width = M_PI; width > 1e-7; width /= 4) {
    const std::vector<double> centre = best;
    const int g = 24;
    std::vector<int> idx(static_cast<size_t>(n - 1), 0);
    for (;;) {
      std::vector<double> ph(static_cast<size_t>(n - 1));
      for (size_t i = 0; i < ph.size(); ++i) ph[i] = centre[i] + width * (2.0 * idx[i] / g - 1.0);
      const double v = rho(ph);
      if (v > best_v) {
        best_v = v;
        best = ph;
      }
      size_t i = 0;
      while (i < idx.size() && ++idx[i] > g) idx[i++] = 0;
      if (i == idx.size()) break;
    }
  }
  return best_v;
}

TEST(Feedback, TheScaledBoundIsMuForTwoAndThreeChannels) {
  std::mt19937_64 g(3);
  std::normal_distribution<double> n01(0, 1);
  for (int n : {2, 3})
    for (int trial = 0; trial < 4; ++trial) {
      CMat M(n, n);
      for (Eigen::Index i = 0; i < n; ++i)
        for (Eigen::Index j = 0; j < n; ++j) M(i, j) = Complex(n01(g), n01(g)) * (i == j ? 1.0 : 3.0);
      const double direct = mu_by_phases(M), bound = mu_upper_bound(M);
      EXPECT_GE(bound, direct * (1 - 1e-9)) << n << " " << trial;  // an upper bound
      EXPECT_NEAR(bound, direct, 1e-5 * direct) << n << " " << trial;  // and tight for <= 3 blocks (Doyle 1982)
      EXPECT_LT(bound, Eigen::JacobiSVD<CMat>(M).singularValues()(0) + 1e-12);  // below the unscaled sigma_max
    }
}

TEST(Feedback, TheMimoDiskMarginOfDecoupledLoopsIsTheSmallerOfTheirs) {
  // Two sampled integrators x+ = x + u, y = x, under u = -k_i y: decoupled; each loop k/(z - 1) has the
  // disk margin of analysis's closed form (alpha = 1.2 for k = 1/2), and all channels at once the smaller.
  StateSpace P, K;
  P.T = K.T = 1.0;
  P.A = Mat::Identity(2, 2);
  P.B = Mat::Identity(2, 2);
  P.C = Mat::Identity(2, 2);
  P.D = Mat::Zero(2, 2);
  K.A = Mat::Zero(0, 0);
  K.B = Mat::Zero(0, 2);
  K.C = Mat::Zero(2, 0);
  K.D = Mat::Zero(2, 2);
  K.D(0, 0) = -0.5;
  K.D(1, 1) = -0.8;
  const FeedbackAnalysis a = analyse_feedback(P, K, true, 4000);
  ASSERT_TRUE(a.stable());
  ASSERT_EQ(a.input_margins.size(), 2u);
  EXPECT_NEAR(a.input_margins[0].disk_alpha, 1.2, 1e-6);
  const double smaller = std::min(a.input_margins[0].disk_alpha, a.input_margins[1].disk_alpha);
  EXPECT_NEAR(a.inputs.alpha, smaller, 1e-4 * smaller);
  EXPECT_NEAR(a.outputs.alpha, smaller, 1e-4 * smaller);
  // Coupled by a rotation the loop-at-a-time margins stay, the MIMO one falls.
  const double c = std::cos(0.6), s = std::sin(0.6);
  Mat R(2, 2);
  R << c, -s, s, c;
  K.D = -0.5 * R;
  const FeedbackAnalysis b = analyse_feedback(P, K, false, 4000);
  ASSERT_TRUE(b.stable());
  for (const auto& m : b.input_margins) EXPECT_GE(m.disk_alpha, b.inputs.alpha * (1 - 1e-3));
  EXPECT_LT(b.inputs.alpha, 1.2);
}

}  // namespace
}  // namespace flexarm
