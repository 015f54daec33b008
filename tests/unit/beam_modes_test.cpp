// Clamped-mass modes: published known answers, exact limits and identities of the eigenproblem.
#include "flexarm/model/beam_modes.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "flexarm/core/error.hpp"
#include "flexarm/core/quadrature.hpp"

namespace flexarm {
namespace {

// De Luca & Siciliano (1991) example: rho = 0.2, l = 0.5, EI = 1 for both links; mh2 = 1, Jh2 = 0.1,
// mp = 0.1, Jp = 0.0005. Link 1 carries hub 2 + link 2 + payload.
BeamSpec deluca_link1() {
  return {0.5, 0.2, 1.0, 1.0 + 0.2 * 0.5 + 0.1, 0.1 + 0.2 * 0.125 / 3.0 + 0.0005 + 0.1 * 0.25, 2};
}
BeamSpec deluca_link2() { return {0.5, 0.2, 1.0, 0.1, 0.0005, 2}; }

// The published values are rounded: accept half a unit of the last printed digit.
void expect_rounded(double value, double published, double unit) {
  EXPECT_LE(std::abs(value - published), 0.5 * unit + 1e-12) << "value " << value << " vs published " << published;
}

TEST(BeamModes, DeLucaSicilianoFrequenciesHz) {
  const auto m1 = compute_clamped_mass_modes(deluca_link1());
  const auto m2 = compute_clamped_mass_modes(deluca_link2());
  expect_rounded(m1.freq_hz[0], 0.48, 0.01);
  expect_rounded(m1.freq_hz[1], 1.80, 0.01);
  expect_rounded(m2.freq_hz[0], 2.18, 0.01);
  expect_rounded(m2.freq_hz[1], 15.91, 0.01);
}

TEST(BeamModes, DeLucaSicilianoTipValuesSlopesAndIntegrals) {
  const auto m1 = compute_clamped_mass_modes(deluca_link1());
  const auto m2 = compute_clamped_mass_modes(deluca_link2());
  const double phi[] = {0.186, 0.215, 0.883, -0.069};
  const double dphi[] = {0.657, -0.560, 2.641, -10.853};
  const double irp[] = {0.007, 0.013, 0.033, 0.054};
  const double irxp[] = {0.002, 0.004, 0.012, 0.016};
  for (int k = 0; k < 4; ++k) {
    const auto& m = k < 2 ? m1 : m2;
    const int j = k % 2;
    SCOPED_TRACE(k);
    expect_rounded(m.phi_tip(j), phi[k], 0.001);
    expect_rounded(m.dphi_tip(j), dphi[k], 0.001);
    expect_rounded(m.int_rho_phi(j), irp[k], 0.001);
    expect_rounded(m.int_rho_x_phi(j), irxp[k], 0.001);
  }
}

TEST(BeamModes, ClampedFreeRootsAreTheClassicalOnes) {
  const auto m = compute_clamped_mass_modes({1.3, 0.7, 2.1, 0.0, 0.0, 4});
  const double expected[] = {1.8751040687, 4.6940911330, 7.8547574382, 10.9955407349};
  for (int j = 0; j < 4; ++j) EXPECT_NEAR(m.beta_l[static_cast<size_t>(j)], expected[j], 1e-9);
  // Classical clamped-free tip value of a mode normalised to int rho phi^2 = rho l: |phi(l)| = 2.
  for (int j = 0; j < 4; ++j) EXPECT_NEAR(std::abs(m.phi_tip(j)), 2.0, 1e-9);
}

TEST(BeamModes, HeavyTipBodyLimits) {
  // A tip body of huge mass M and inertia J (l = rho = EI = 1): the two lowest modes are the tip body
  // swinging on the (nearly massless) cantilever, w^2 = eig(K_tip, diag(M, J)) with the cantilever tip
  // stiffness K_tip = EI/l^3 [[12, -6l], [-6l, 4l^2]] -> w^2 = (8 -+ sqrt(52)) / 1e9; the third tends to
  // the first clamped-clamped mode, cos(x) cosh(x) = 1 at x = 4.7300407449. beta l = sqrt(w) here.
  const auto m = compute_clamped_mass_modes({1.0, 1.0, 1.0, 1e9, 1e9, 3});
  EXPECT_NEAR(m.beta_l[0], std::pow((8.0 - std::sqrt(52.0)) / 1e9, 0.25), 1e-3 * m.beta_l[0]);
  EXPECT_NEAR(m.beta_l[1], std::pow((8.0 + std::sqrt(52.0)) / 1e9, 0.25), 1e-3 * m.beta_l[1]);
  EXPECT_NEAR(m.beta_l[2], 4.7300407449, 1e-4);
}

class BeamIdentities : public ::testing::TestWithParam<BeamSpec> {};

TEST_P(BeamIdentities, OrthonormalInTheMassInnerProductWithTipBody) {
  const BeamSpec s = GetParam();
  const auto m = compute_clamped_mass_modes(s);
  const auto rule = composite_gauss_legendre(0.0, s.length, 24, 24);
  for (int i = 0; i < m.count(); ++i)
    for (int j = 0; j < m.count(); ++j) {
      double v = s.tip_mass * m.phi_tip(i) * m.phi_tip(j) + s.tip_inertia * m.dphi_tip(i) * m.dphi_tip(j);
      for (size_t k = 0; k < rule.nodes.size(); ++k)
        v += rule.weights[k] * s.mass_per_length * m.shape(i, rule.nodes[k]) * m.shape(j, rule.nodes[k]);
      EXPECT_NEAR(v / m.modal_mass, i == j ? 1.0 : 0.0, 1e-11) << i << "," << j;
    }
}

TEST_P(BeamIdentities, RayleighQuotientGivesTheFrequency) {
  // int EI phi_i'' phi_j'' = m w_i^2 delta_ij checks the roots and the shapes independently of the
  // mass normalisation's own quadrature (different integrand, second derivatives).
  const BeamSpec s = GetParam();
  const auto m = compute_clamped_mass_modes(s);
  const auto rule = composite_gauss_legendre(0.0, s.length, 24, 24);
  for (int i = 0; i < m.count(); ++i)
    for (int j = 0; j < m.count(); ++j) {
      double v = 0.0;
      for (size_t k = 0; k < rule.nodes.size(); ++k)
        v += rule.weights[k] * s.EI * m.shape(i, rule.nodes[k], 2) * m.shape(j, rule.nodes[k], 2);
      const double wi = m.omega[static_cast<size_t>(i)];
      EXPECT_NEAR(v / (m.modal_mass * wi * wi), i == j ? 1.0 : 0.0, 1e-9) << i << "," << j;
    }
}

TEST_P(BeamIdentities, BoundaryConditionsAndSign) {
  const BeamSpec s = GetParam();
  const auto m = compute_clamped_mass_modes(s);
  for (int j = 0; j < m.count(); ++j) {
    const double w2 = m.omega[static_cast<size_t>(j)] * m.omega[static_cast<size_t>(j)];
    const double l = s.length;
    EXPECT_NEAR(m.shape(j, 0.0), 0.0, 1e-12);
    EXPECT_NEAR(m.shape(j, 0.0, 1), 0.0, 1e-11);
    const double moment = s.EI * m.shape(j, l, 2), moment_scale = s.EI * std::abs(m.ddphi_root(j));
    EXPECT_NEAR(moment - s.tip_inertia * w2 * m.shape(j, l, 1), 0.0, 1e-10 * moment_scale);
    const double shear = s.EI * m.shape(j, l, 3);
    EXPECT_NEAR(shear + s.tip_mass * w2 * m.shape(j, l), 0.0, 1e-10 * moment_scale * m.beta_l[static_cast<size_t>(j)] / l);
    EXPECT_GT(m.ddphi_root(j), 0.0);
  }
}

INSTANTIATE_TEST_SUITE_P(Specs, BeamIdentities,
                         ::testing::Values(BeamSpec{0.5, 0.2, 1.0, 0.0, 0.0, 4}, BeamSpec{0.5, 0.2, 1.0, 0.1, 0.0005, 4},
                                           BeamSpec{0.3493, 0.7597, 2.690, 1.578, 0.01925, 4},
                                           BeamSpec{0.2975, 0.2659, 0.4614, 0.357, 0.0, 4},
                                           BeamSpec{2.0, 3.0, 50.0, 30.0, 5.0, 4}));

TEST(BeamModes, RejectsNonPhysicalData) {
  EXPECT_THROW(compute_clamped_mass_modes({0.0, 0.2, 1.0, 0, 0, 2}), InputError);
  EXPECT_THROW(compute_clamped_mass_modes({0.5, -0.2, 1.0, 0, 0, 2}), InputError);
  EXPECT_THROW(compute_clamped_mass_modes({0.5, 0.2, NAN, 0, 0, 2}), InputError);
  EXPECT_THROW(compute_clamped_mass_modes({0.5, 0.2, 1.0, -1, 0, 2}), InputError);
  EXPECT_THROW(compute_clamped_mass_modes({0.5, 0.2, 1.0, 0, 0, 0}), InputError);
}

}  // namespace
}  // namespace flexarm
