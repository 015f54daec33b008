// The assembled arm model against independent computations: the exact kinetic energy of the bodies
// by quadrature, finite differences of B, the Lagrangian identities, and the linearisation.
#include "flexarm/model/arm_model.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "flexarm/core/quadrature.hpp"
#include "flexarm/model/arm_dynamics.hpp"

#include "deluca_arm.hpp"
#include "test_support.hpp"

namespace flexarm {
namespace {

using testing::deluca;

ArmParams paper_like(int n1, int n2) {
  ArmParams p;
  p.links[0] = {0.3493, 0.7597, 2.690, n1};
  p.links[1] = {0.2975, 0.2659, 0.4614, n2};
  p.hubs[0] = {0.0, 0.063536};
  p.hubs[1] = {1.3419, 0.0030196};
  p.payload = {0.157, 0.0002};
  p.damping.modal_zeta = 0.02;
  p.damping.joint_viscous = {0.01, 0.002};
  p.hubs[1].stator_inertia = 0.002;
  return p;
}

Mat2 rot(double a) {
  Mat2 r;
  r << std::cos(a), -std::sin(a), std::sin(a), std::cos(a);
  return r;
}

// Kinetic energy of every body by quadrature with no truncation: the reference for B(q). The link-2
// base frame is R(θ1)·R(w1e′)·R(θ2) with exact rotations, or, with `linearised_E1`, R(θ1)·E1·R(θ2) with
// De Luca–Siciliano's E1 = I + w1e′ J kept inside the positions (not a rotation).
double body_kinetic_energy(const ArmModel& model, const PayloadParams& pl, const Vec& q, const Vec& qd,
                           bool linearised_E1) {
  const auto& P = model.params();
  const auto& M1 = model.modes(0);
  const auto& M2 = model.modes(1);
  const int n1 = M1.count(), n2 = M2.count();
  const Vec d1 = q.segment(2, n1), d2 = q.segment(2 + n1, n2);
  const Vec dd1 = qd.segment(2, n1), dd2 = qd.segment(2 + n1, n2);
  Mat2 S;
  S << 0, -1, 1, 0;
  const double l1 = P.links[0].length, l2 = P.links[1].length;
  auto w = [](const BeamModes& m, const Vec& d, double x, int order) {
    double v = 0.0;
    for (int j = 0; j < m.count(); ++j) v += m.shape(j, x, order) * d(j);
    return v;
  };
  const Mat2 R1 = rot(q(0));
  auto v1 = [&](double x) {
    return Vec2(qd(0) * R1 * S * Vec2(x, w(M1, d1, x, 0)) + R1 * Vec2(0.0, w(M1, dd1, x, 0)));
  };
  double T = 0.5 * P.hubs[0].inertia * qd(0) * qd(0);
  const auto r1 = composite_gauss_legendre(0.0, l1, 8, 16);
  for (size_t k = 0; k < r1.nodes.size(); ++k) T += 0.5 * r1.weights[k] * P.links[0].mass_per_length * v1(r1.nodes[k]).squaredNorm();
  const Vec2 v1e = v1(l1);
  const double a = w(M1, d1, l1, 1), adot = w(M1, dd1, l1, 1);
  const double Omega = qd(0) + qd(1) + adot;
  const Mat2 R2 = rot(q(0) + q(1) + a);
  Mat2 E1;
  E1 << 1.0, -a, a, 1.0;
  const Mat2 R2l = rot(q(1));
  auto v2 = [&](double x) {
    const Vec2 v(x, w(M2, d2, x, 0)), vdot(0.0, w(M2, dd2, x, 0));
    if (!linearised_E1) return Vec2(v1e + Omega * R2 * S * v + R2 * vdot);
    // d/dt [R1 E1 R2 v] with d/dt E1 = adot S (S commutes with E1 and R2).
    return Vec2(v1e + R1 * ((qd(0) + qd(1)) * E1 * S * R2l * v + adot * S * R2l * v + E1 * R2l * vdot));
  };
  T += 0.5 * P.hubs[1].mass * v1e.squaredNorm() + 0.5 * P.hubs[1].inertia * Omega * Omega;
  T += 0.5 * P.hubs[1].stator_inertia * (qd(0) + adot) * (qd(0) + adot);  // rotates with link 1's tip
  const auto r2 = composite_gauss_legendre(0.0, l2, 8, 16);
  for (size_t k = 0; k < r2.nodes.size(); ++k) T += 0.5 * r2.weights[k] * P.links[1].mass_per_length * v2(r2.nodes[k]).squaredNorm();
  const double Op = Omega + w(M2, dd2, l2, 1);
  T += 0.5 * pl.mass * v2(l2).squaredNorm() + 0.5 * pl.inertia * Op * Op;
  return T;
}

ArmParams with_expansion(ArmParams p, InertiaExpansion e) {
  p.inertia_expansion = e;
  return p;
}

Vec random_vec(std::mt19937& g, int n, double scale) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Vec v(n);
  for (int i = 0; i < n; ++i) v(i) = scale * u(g);
  return v;
}

// Configurations with deflections of realistic size (a few mm).
Vec random_q(std::mt19937& g, int n) {
  Vec q = random_vec(g, n, 0.003);
  q(0) = random_vec(g, 1, 1.5)(0);
  q(1) = random_vec(g, 1, 1.5)(0);
  return q;
}

class ArmModelTest : public ::testing::TestWithParam<ArmParams> {};

TEST_P(ArmModelTest, InertiaMatrixIsSymmetricPositiveDefinite) {
  const ArmModel model(GetParam());
  std::mt19937 g(1);
  for (int trial = 0; trial < 50; ++trial) {
    const Vec q = random_q(g, model.nq());
    Mat B;
    mass_matrix(model.nominal_inertia(), q, B);
    FLEXARM_EXPECT_MATRIX_NEAR(B, B.transpose(), 1e-15 * B.norm());
    Eigen::SelfAdjointEigenSolver<Mat> eig(B);
    EXPECT_GT(eig.eigenvalues().minCoeff(), 0.0);
  }
}

TEST_P(ArmModelTest, KineticEnergyMatchesExactBodiesToFirstOrderInDeflection) {
  // The consistent expansion against exact rotations; De Luca–Siciliano's closed form against the
  // same bodies placed with its linearised E1 (the positions its published coefficients start from).
  const ArmModel model(GetParam());
  const bool literal = model.params().inertia_expansion == InertiaExpansion::kDeLucaSiciliano;
  const int n = model.nq();
  std::mt19937 g(2);
  for (int trial = 0; trial < 5; ++trial) {
    Vec q = random_q(g, n);
    const Vec dir = q.tail(n - 2) / 0.003;  // deflection direction, O(1) entries
    const Vec qd = random_vec(g, n, 1.0);
    auto err = [&](double eps) {
      q.tail(n - 2) = eps * dir;
      Mat B;
      mass_matrix(model.nominal_inertia(), q, B);
      const double Tb = 0.5 * qd.dot(B * qd);
      return std::abs(Tb - body_kinetic_energy(model, model.params().payload, q, qd, literal));
    };
    // Exact (round-off) with no deflection; second order in the deflection otherwise: halving the
    // deflection divides the error by 4. A wrong first-order term would divide it by 2.
    const double Tscale = body_kinetic_energy(model, model.params().payload, q, qd, literal);
    EXPECT_LE(err(0.0), 1e-13 * Tscale);
    const double e1 = err(4e-3), e2 = err(2e-3), e3 = err(1e-3);
    EXPECT_GT(e1, 1e-12 * Tscale);
    EXPECT_NEAR(e1 / e2, 4.0, 0.2);
    EXPECT_NEAR(e2 / e3, 4.0, 0.2);
  }
}

TEST_P(ArmModelTest, InertiaDerivativeMatchesFiniteDifferences) {
  const ArmModel model(GetParam());
  const int n = model.nq();
  std::mt19937 g(3);
  const Vec q = random_q(g, n);
  for (int k = 0; k < n; ++k) {
    Mat dB, Bp, Bm;
    mass_matrix_derivative(model.nominal_inertia(), q, k, dB);
    const double h = 1e-6;
    Vec qp = q, qm = q;
    qp(k) += h;
    qm(k) -= h;
    mass_matrix(model.nominal_inertia(), qp, Bp);
    mass_matrix(model.nominal_inertia(), qm, Bm);
    FLEXARM_EXPECT_MATRIX_NEAR(dB, (Bp - Bm) / (2 * h), 1e-8 * (1.0 + dB.norm())) << "k = " << k;
  }
}

TEST_P(ArmModelTest, BiasForcesFollowTheLagrangian) {
  // h = Bdot qd - 1/2 d/dq (qd^T B qd), both parts by central differences of B(q).
  const ArmModel model(GetParam());
  const int n = model.nq();
  std::mt19937 g(4);
  ArmWorkspace ws(model);
  for (int trial = 0; trial < 5; ++trial) {
    const Vec q = random_q(g, n), qd = random_vec(g, n, 2.0);
    Vec h;
    bias_forces(model.nominal_inertia(), q, qd, ws, h);
    const double eps = 1e-6;
    Mat Bp, Bm;
    mass_matrix(model.nominal_inertia(), q + eps * qd, Bp);
    mass_matrix(model.nominal_inertia(), q - eps * qd, Bm);
    Vec ref = (Bp - Bm) / (2 * eps) * qd;
    for (int i = 0; i < n; ++i) {
      Vec qp = q, qm = q;
      qp(i) += eps;
      qm(i) -= eps;
      mass_matrix(model.nominal_inertia(), qp, Bp);
      mass_matrix(model.nominal_inertia(), qm, Bm);
      ref(i) -= 0.5 * (qd.dot(Bp * qd) - qd.dot(Bm * qd)) / (2 * eps);
    }
    FLEXARM_EXPECT_MATRIX_NEAR(h, ref, 1e-7 * (1.0 + ref.norm()));
  }
}

TEST_P(ArmModelTest, ChristoffelMatrixPassivityProperty) {
  const ArmModel model(GetParam());
  const int n = model.nq();
  std::mt19937 g(5);
  ArmWorkspace ws(model);
  for (int trial = 0; trial < 20; ++trial) {
    const Vec q = random_q(g, n), qd = random_vec(g, n, 3.0);
    Mat C, Bdot = Mat::Zero(n, n), dB;
    coriolis_matrix(model.nominal_inertia(), q, qd, C);
    for (int k = 0; k < n; ++k) {
      mass_matrix_derivative(model.nominal_inertia(), q, k, dB);
      Bdot += dB * qd(k);
    }
    Vec h;
    bias_forces(model.nominal_inertia(), q, qd, ws, h);
    const double scale = 1.0 + Bdot.norm() * qd.norm();
    FLEXARM_EXPECT_MATRIX_NEAR(C * qd, h, 1e-14 * scale);
    const Mat N = Bdot - 2.0 * C;
    EXPECT_LE((N + N.transpose()).norm(), 1e-14 * scale);      // Bdot - 2C is skew-symmetric
    EXPECT_LE(std::abs(qd.dot((0.5 * Bdot - C) * qd)), 1e-14 * scale * qd.norm());
  }
}

TEST_P(ArmModelTest, RigidJointTermsGiveTheJointBlocksAtZeroDeflection) {
  const ArmModel model(GetParam());
  const int n = model.nq();
  std::mt19937 g(9);
  for (const double mass : {0.0, 0.7}) {
    const InertiaTerms full = model.inertia_terms({mass, 0.01}), rigid = rigid_joint_terms(full);
    for (int trial = 0; trial < 10; ++trial) {
      Vec q = Vec::Zero(n), qd = Vec::Zero(n);
      q.head(2) = random_q(g, n).head(2);
      qd.head(2) = random_vec(g, 2, 3.0);
      Mat B, C, Br, Cr;
      mass_matrix(full, q, B);
      coriolis_matrix(full, q, qd, C);
      mass_matrix(rigid, q.head(2), Br);
      coriolis_matrix(rigid, q.head(2), qd.head(2), Cr);
      ASSERT_EQ(Br.rows(), 2);
      FLEXARM_EXPECT_MATRIX_NEAR(Br, B.topLeftCorner(2, 2), 1e-15 * B.norm());
      FLEXARM_EXPECT_MATRIX_NEAR(Cr, C.topLeftCorner(2, 2), 1e-15 * (1.0 + C.norm()));
      // And it is not the joint block at a deflected configuration (the restriction is only exact at zero).
      q.tail(n - 2) = random_q(g, n).tail(n - 2);
      mass_matrix(full, q, B);
      EXPECT_GT((Br - B.topLeftCorner(2, 2)).norm(), 1e-9 * B.norm());
    }
  }
}

TEST_P(ArmModelTest, LinearisationMatchesFiniteDifferences) {
  const ArmModel model(GetParam());
  const int n = model.nq();
  std::mt19937 g(6);
  const Vec q = random_q(g, n), qd = random_vec(g, n, 1.0);
  const Vec2 tau(0.3, -0.1);
  const auto lin = linearize(model, model.nominal_inertia(), q, qd, tau);
  ArmWorkspace ws(model);
  auto f = [&](const Vec& x, const Vec2& u) {
    EXPECT_TRUE(forward_dynamics(model, model.nominal_inertia(), x.head(n), x.tail(n), u, ws));
    Vec out(2 * n);
    out << x.tail(n), ws.qdd;
    return out;
  };
  Vec x(2 * n);
  x << q, qd;
  Mat A(2 * n, 2 * n), Bu(2 * n, 2);
  const double h = 1e-6;
  for (int j = 0; j < 2 * n; ++j) {
    Vec xp = x, xm = x;
    xp(j) += h;
    xm(j) -= h;
    A.col(j) = (f(xp, tau) - f(xm, tau)) / (2 * h);
  }
  for (int j = 0; j < 2; ++j) {
    Vec2 up = tau, um = tau;
    up(j) += h;
    um(j) -= h;
    Bu.col(j) = (f(x, up) - f(x, um)) / (2 * h);
  }
  FLEXARM_EXPECT_MATRIX_NEAR(lin.A, A, 1e-6 * A.norm());
  FLEXARM_EXPECT_MATRIX_NEAR(lin.Bu, Bu, 1e-6 * Bu.norm());
  FLEXARM_EXPECT_MATRIX_NEAR(lin.xdot0, f(x, tau), 1e-12 * lin.xdot0.norm());
}

TEST_P(ArmModelTest, PayloadChangeAltersOnlyMassTermsAsAPointMassAtTheTip) {
  // A change dm of tip mass adds dm J^T J to B (J = d tip / dq, by finite differences of the tip
  // kinematics); a change dJ of tip inertia adds dJ r r^T, r = d(absolute tip angle)/dqd.
  // Exact at zero deflection, where the truncation of B plays no role.
  const ArmModel model(GetParam());
  const int n = model.nq();
  std::mt19937 g(7);
  Vec q = random_q(g, n);
  q.tail(n - 2).setZero();
  PayloadParams heavier = model.params().payload;
  heavier.mass += 0.25;
  heavier.inertia += 0.003;
  Mat B0, B1;
  mass_matrix(model.nominal_inertia(), q, B0);
  mass_matrix(model.inertia_terms(heavier), q, B1);
  Mat J(2, n);
  for (int k = 0; k < n; ++k) {
    Vec qp = q, qm = q;
    qp(k) += 1e-6;
    qm(k) -= 1e-6;
    J.col(k) = (model.tip_position(qp) - model.tip_position(qm)) / 2e-6;
  }
  Vec r = Vec::Zero(n);
  r(0) = r(1) = 1.0;
  r.segment(2, model.n_modes(0)) = model.modes(0).dphi_tip;
  r.segment(2 + model.n_modes(0), model.n_modes(1)) = model.modes(1).dphi_tip;
  const Mat expected = 0.25 * J.transpose() * J + 0.003 * r * r.transpose();
  FLEXARM_EXPECT_MATRIX_NEAR(B1 - B0, expected, 1e-8 * expected.norm());
}

INSTANTIATE_TEST_SUITE_P(Arms, ArmModelTest,
                         ::testing::Values(deluca(), paper_like(2, 2), paper_like(1, 3), paper_like(4, 4),
                                           with_expansion(deluca(), InertiaExpansion::kDeLucaSiciliano),
                                           with_expansion(paper_like(2, 2), InertiaExpansion::kDeLucaSiciliano),
                                           with_expansion(paper_like(1, 3), InertiaExpansion::kDeLucaSiciliano)));

// Issue #18's numbers, from an independent implementation, on De Luca–Siciliano's example arm at
// q = (0.3, π/4, 0.05, −0.01, 0.02, 0.002): the two expansions agree to round-off at zero deflection;
// away from it they differ only in B13, B14, B33, B34, B44 (1-based), by 6.7e-4 (2.2e-3 of ‖B‖), and
// by 13–17 % in h at q̇ = (0.5, −0.8, 0.3, −0.2, 0.4, −0.6).
TEST(ArmModel, DeLucaSicilianoClosedFormDiffersFromTheConsistentExpansionAsPublished) {
  const ArmModel cons(deluca()), dls(with_expansion(deluca(), InertiaExpansion::kDeLucaSiciliano));
  Vec q(6), qd(6);
  q << 0.3, M_PI / 4, 0.05, -0.01, 0.02, 0.002;
  qd << 0.5, -0.8, 0.3, -0.2, 0.4, -0.6;
  Mat Bc, Bd;
  Vec q0 = q;
  q0.tail(4).setZero();
  mass_matrix(cons.nominal_inertia(), q0, Bc);
  mass_matrix(dls.nominal_inertia(), q0, Bd);
  FLEXARM_EXPECT_MATRIX_NEAR(Bc, Bd, 1e-15 * Bc.norm());
  mass_matrix(cons.nominal_inertia(), q, Bc);
  mass_matrix(dls.nominal_inertia(), q, Bd);
  const Mat dB = Bd - Bc;
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 6; ++j) {
      const bool listed = (std::min(i, j) == 0 && std::max(i, j) >= 2 && std::max(i, j) <= 3) ||
                          (i >= 2 && i <= 3 && j >= 2 && j <= 3);
      if (!listed) {
        EXPECT_EQ(dB(i, j), 0.0) << "B" << i + 1 << j + 1;
      }
    }
  EXPECT_NEAR(dB(0, 2), 6.70e-4, 0.005e-4);  // the largest entry
  EXPECT_DOUBLE_EQ(dB.cwiseAbs().maxCoeff(), std::abs(dB(0, 2)));
  EXPECT_NEAR(dB.norm() / Bc.norm(), 1.8e-3, 0.05e-3);
  // The difference is first order in the deflection: it halves with the deflection.
  Vec qh = q;
  qh.tail(4) *= 0.5;
  Mat Bch, Bdh;
  mass_matrix(cons.nominal_inertia(), qh, Bch);
  mass_matrix(dls.nominal_inertia(), qh, Bdh);
  EXPECT_NEAR((Bdh - Bch).norm() / dB.norm(), 0.5, 1e-12);
  ArmWorkspace wc(cons), wd(dls);
  Vec hc, hd;
  bias_forces(cons.nominal_inertia(), q, qd, wc, hc);
  bias_forces(dls.nominal_inertia(), q, qd, wd, hd);
  const double rel_h = (hd - hc).norm() / hc.norm();
  EXPECT_GT(rel_h, 0.13);
  EXPECT_LT(rel_h, 0.17);
  EXPECT_EQ((hd - hc).tail(2).norm(), 0.0);  // link 2's rows do not change

  // The quadrature reference discriminates: the consistent B against the literal bodies' energy is
  // wrong at first order (halving the deflection halves the error), De Luca–Siciliano's at second.
  auto err = [&](const ArmModel& m, double eps) {
    Vec x = q;
    x.tail(4) *= eps;
    Mat B;
    mass_matrix(m.nominal_inertia(), x, B);
    return std::abs(0.5 * qd.dot(B * qd) - body_kinetic_energy(m, m.params().payload, x, qd, true));
  };
  EXPECT_NEAR(err(cons, 0.02) / err(cons, 0.01), 2.0, 0.05);
  EXPECT_NEAR(err(dls, 0.02) / err(dls, 0.01), 4.0, 0.2);
}

TEST(ArmModel, RigidPartIsTheTwoLinkArm) {
  const ArmModel model(deluca());
  Vec q = Vec::Zero(model.nq());
  q(1) = 0.7;
  Mat B;
  mass_matrix(model.nominal_inertia(), q, B);
  // Rigid two-link arm: link inertias about their joints, link-2 group mass 1.2 kg, first moment sx.
  const double l1 = 0.5, l2 = 0.5, rho = 0.2, mp = 0.1, Jp = 0.0005;
  const double I1 = 0.1 + rho * l1 * l1 * l1 / 3, M2 = 1.0 + rho * l2 + mp;
  const double I2 = 0.1 + rho * l2 * l2 * l2 / 3 + mp * l2 * l2 + Jp, sx = rho * l2 * l2 / 2 + mp * l2;
  EXPECT_NEAR(B(0, 0), I1 + M2 * l1 * l1 + I2 + 2 * sx * l1 * std::cos(0.7), 1e-14);
  EXPECT_NEAR(B(0, 1), I2 + sx * l1 * std::cos(0.7), 1e-14);
  EXPECT_NEAR(B(1, 1), I2, 1e-14);
}

TEST(ArmModel, StiffnessDampingAndTipKinematics) {
  const ArmModel model(paper_like(2, 2));
  const auto& K = model.stiffness();
  const auto& D = model.damping();
  EXPECT_EQ(K(0, 0), 0.0);
  EXPECT_EQ(K(1, 1), 0.0);
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 2; ++j) {
      const auto& m = model.modes(i);
      const int k = model.delta_index(i, j);
      const double w = m.omega[static_cast<size_t>(j)];
      EXPECT_NEAR(K(k, k), m.modal_mass * w * w, 1e-12 * K(k, k));
      EXPECT_NEAR(D(k, k), 2 * 0.02 * m.modal_mass * w, 1e-12 * D(k, k));
    }
  EXPECT_EQ(D(0, 0), 0.01);
  Vec q = Vec::Zero(model.nq());
  EXPECT_NEAR((model.tip_position(q) - Vec2(0.3493 + 0.2975, 0.0)).norm(), 0.0, 1e-15);
  q(1) = M_PI / 2;
  EXPECT_NEAR((model.tip_position(q) - Vec2(0.3493, 0.2975)).norm(), 0.0, 1e-15);

  // Link 1 bent, link 2 straight at theta = 0: link 2 leaves link 1's tip (l1, w1e) along its tangent,
  // rotated by the slope a (consistent) or along De Luca–Siciliano's E1 (l2, 0) = (l2, a l2).
  q.setZero();
  q(2) = 0.02;
  q(3) = -0.004;
  const double a = model.modes(0).dphi_tip.dot(q.segment(2, 2)), w1e = model.modes(0).phi_tip.dot(q.segment(2, 2));
  ASSERT_GT(std::abs(a), 1e-3);
  EXPECT_NEAR((model.tip_position(q) - Vec2(0.3493 + 0.2975 * std::cos(a), w1e + 0.2975 * std::sin(a))).norm(), 0.0,
              1e-15);
  ArmParams p = paper_like(2, 2);
  p.inertia_expansion = InertiaExpansion::kDeLucaSiciliano;
  const ArmModel dls(p);
  EXPECT_NEAR((dls.tip_position(q) - Vec2(0.3493 + 0.2975, w1e + 0.2975 * a)).norm(), 0.0, 1e-15);
}

TEST(ArmModel, LockedJointFrequenciesSolveTheDeflectionEigenproblem) {
  // With both joints locked the deflections obey B_dd(q) dd'' + K_dd d = 0: det(K_dd - w^2 B_dd) = 0.
  const ArmModel model(deluca());
  Vec q = Vec::Zero(model.nq());
  const Vec f = locked_joint_frequencies_hz(model, model.nominal_inertia(), q);
  Mat B;
  mass_matrix(model.nominal_inertia(), q, B);
  const int nd = model.nq() - 2;
  for (int i = 0; i < nd; ++i) {
    const double w2 = std::pow(2 * M_PI * f(i), 2);
    const Mat M = model.stiffness().bottomRightCorner(nd, nd) - w2 * B.bottomRightCorner(nd, nd);
    EXPECT_LE(std::abs(M.determinant()), 1e-9 * std::pow(model.stiffness().norm(), nd));
  }
}

}  // namespace
}  // namespace flexarm

namespace flexarm {
namespace {

TEST_P(ArmModelTest, JointSpaceInversionGivesTheCommandedJointAcceleration) {
  // tau = M a + N from joint_space_dynamics must make forward dynamics return thetadd = a exactly.
  const ArmModel model(GetParam());
  const int n = model.nq();
  std::mt19937 g(8);
  ArmWorkspace ws(model), ws2(model);
  for (int trial = 0; trial < 10; ++trial) {
    const Vec q = random_q(g, n), qd = random_vec(g, n, 1.0);
    const Vec2 a(0.7, -1.3);
    const auto js = joint_space_dynamics(model, model.nominal_inertia(), q, qd, ws);
    const Vec2 tau = js.M * a + js.N;
    ASSERT_TRUE(forward_dynamics(model, model.nominal_inertia(), q, qd, tau, ws2));
    FLEXARM_EXPECT_MATRIX_NEAR(ws2.qdd.head(2), a, 1e-8 * (1.0 + a.norm()));  // 4 + 4 modes: K ~ 1e5
    // and M is the inverse of the joint block of B^-1 (the inertia the joints see)
    Mat B;
    mass_matrix(model.nominal_inertia(), q, B);
    const Mat2 Binv_tt = B.inverse().topLeftCorner(2, 2);
    FLEXARM_EXPECT_MATRIX_NEAR(js.M, Binv_tt.inverse(), 1e-10 * js.M.norm());
  }
}

}  // namespace
}  // namespace flexarm

#include "flexarm/core/spd_factor.hpp"

namespace flexarm {
namespace {

TEST(SpdFactor, SolvesAsEigensLltForEverySizeAndRefusesWhatIsNotPositiveDefinite) {
  // The fixed-size L D L^T of sizes 1..10 and the dynamic LLT beyond (12) against Eigen's LLT:
  // solutions of a 3-column right-hand side to 1e-12 relative on matrices of condition ~1e4; a NaN or an
  // infinity anywhere in the lower triangle is refused.
  std::srand(7);
  for (int n : {1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 12}) {
    const Mat G = Mat::Random(n, n);
    const Vec d = Vec::LinSpaced(n, 1e-4, 1.0);
    const Eigen::HouseholderQR<Mat> qr(G);
    const Mat Q = qr.householderQ();
    const Mat A = Q * d.asDiagonal() * Q.transpose();
    SpdFactor f(n);
    ASSERT_TRUE(f.compute(A)) << n;
    Mat x = Mat::Random(n, 3);
    const Mat expected = A.llt().solve(x);
    f.solve_in_place(x);
    EXPECT_LT((x - expected).norm(), 1e-12 * expected.norm() * 1e4) << n;
    EXPECT_LT((A * x - Mat(A * expected)).norm(), 1e-12 * expected.norm()) << n;
    const SpdFactor copy = f;  // a copy keeps the factor
    Vec v = Vec::Ones(n);
    copy.solve_in_place(v);
    EXPECT_LT((A * v - Vec::Ones(n)).norm(), 1e-10) << n;
    Mat indefinite = A;
    indefinite(n - 1, n - 1) = -1.0;
    EXPECT_FALSE(f.compute(indefinite)) << n;
    Mat nan = A;
    nan(0, 0) = std::nan("");
    EXPECT_FALSE(f.compute(nan)) << n;
    if (n > 1) {
      for (const double bad : {std::nan(""), double(INFINITY)}) {
        Mat below = A;
        below(n - 1, 0) = bad;  // reaches only the last pivot
        EXPECT_FALSE(f.compute(below)) << n << " " << bad;
      }
    }
  }
}

}  // namespace
}  // namespace flexarm
