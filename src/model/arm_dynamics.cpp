#include "flexarm/model/arm_dynamics.hpp"

#include <cmath>

#include <Eigen/Eigenvalues>

#include "flexarm/core/error.hpp"
#include "flexarm/model/arm_dynamics_t.hpp"

namespace flexarm {
namespace {

constexpr int kTheta2 = 1;

}  // namespace

ArmWorkspace::ArmWorkspace(const ArmModel& model)
    : B(model.nq(), model.nq()),
      llt(model.nq()),
      h(model.nq()),
      g(model.nq()),
      rhs(model.nq()),
      qdd(model.nq()),
      tmp_nn(model.nq(), model.nq()),
      llt_dd(model.nq() - 2),
      X_dt(model.nq() - 2, 2) {
  const size_t nt = model.nominal_inertia().terms.size();
  grad.assign(nt, Vec::Zero(model.nq()));
  alpha.assign(nt, 0.0);
  xq.assign(nt, 0.0);
  yq.assign(nt, 0.0);
  gq.assign(nt, 0.0);
}

void mass_matrix(const InertiaTerms& terms, const Eigen::Ref<const Vec>& q, Mat& B) {
  B = terms.B_const;
  add_inertia_terms<double>(terms, q, 1.0, B);  // model/arm_dynamics_t.hpp: the Jets' code too
}

void mass_matrix_derivative(const InertiaTerms& terms, const Eigen::Ref<const Vec>& q, int k, Mat& dB) {
  const double c = std::cos(q(kTheta2)), s = std::sin(q(kTheta2));
  dB.setZero(q.size(), q.size());
  Vec g(q.size());
  for (const auto& m : terms.terms) {
    inertia_term_value<double>(m, c, s, q, &g);
    dB.noalias() += g(k) * m.S;
  }
}

void bias_forces(const InertiaTerms& terms, const Eigen::Ref<const Vec>& q, const Eigen::Ref<const Vec>& qd,
                 ArmWorkspace& ws, Vec& h) {
  h.setZero(q.size());
  add_bias_forces<double>(terms, q, qd, 1.0, h, ws.g, {&ws.grad, &ws.alpha, &ws.xq, &ws.yq, &ws.gq});
}

void coriolis_matrix(const InertiaTerms& terms, const Eigen::Ref<const Vec>& q, const Eigen::Ref<const Vec>& qd,
                     Mat& C) {
  const double c = std::cos(q(kTheta2)), s = std::sin(q(kTheta2));
  const auto n = q.size();
  C.setZero(n, n);
  Vec g(n), Sqd(n);
  // C = 1/2 sum_m [ (g.qd) S + (S qd) g^T - g (S qd)^T ]
  for (const auto& m : terms.terms) {
    inertia_term_value<double>(m, c, s, q, &g);
    Sqd = m.x * m.y.dot(qd) + m.y * m.x.dot(qd);
    C.noalias() += (0.5 * g.dot(qd)) * m.S;
    C.noalias() += 0.5 * Sqd * g.transpose();
    C.noalias() -= 0.5 * g * Sqd.transpose();
  }
}

bool forward_dynamics(const ArmModel& model, const InertiaTerms& terms, const Eigen::Ref<const Vec>& q,
                      const Eigen::Ref<const Vec>& qd, const Vec2& tau, ArmWorkspace& ws) {
  return forward_dynamics(terms, model.stiffness().diagonal(), model.damping().diagonal(), q, qd, tau, ws);
}

bool forward_dynamics(const InertiaTerms& terms, const Eigen::Ref<const Vec>& k, const Eigen::Ref<const Vec>& d,
                      const Eigen::Ref<const Vec>& q, const Eigen::Ref<const Vec>& qd, const Vec2& tau, ArmWorkspace& ws) {
  mass_matrix(terms, q, ws.B);
  if (!ws.llt.compute(ws.B)) return false;
  bias_forces(terms, q, qd, ws, ws.h);
  ws.rhs.noalias() = -ws.h;
  ws.rhs.noalias() -= k.cwiseProduct(q);
  ws.rhs.noalias() -= d.cwiseProduct(qd);
  ws.rhs(0) += tau(0);
  ws.rhs(1) += tau(1);
  ws.qdd = ws.rhs;
  ws.llt.solve_in_place(ws.qdd);
  return true;
}

void state_jacobian(const ArmModel& model, const InertiaTerms& terms, const Eigen::Ref<const Vec>& q,
                    const Eigen::Ref<const Vec>& qd, ArmWorkspace& ws, Eigen::Ref<Mat> J) {
  state_jacobian(terms, model.stiffness().diagonal(), model.damping().diagonal(), q, qd, ws, J);
}

void state_jacobian(const InertiaTerms& terms, const Eigen::Ref<const Vec>& k, const Eigen::Ref<const Vec>& d,
                    const Eigen::Ref<const Vec>& q, const Eigen::Ref<const Vec>& qd, ArmWorkspace& ws, Eigen::Ref<Mat> J) {
  const auto n = q.size();
  const double c = std::cos(q(kTheta2)), s = std::sin(q(kTheta2));
  J.setZero();
  J.block(0, n, n, n).setIdentity();
  Mat& G = ws.tmp_nn;
  Vec Sqdd(n), Sqd(n), w(n), Hqd(n);
  // Position block: d/dq of (B qdd + h + K q) at fixed qdd, negated and solved with B.
  G = k.asDiagonal();
  for (size_t i = 0; i < terms.terms.size(); ++i) {
    const auto& m = terms.terms[i];
    const Vec& g = ws.grad[i];
    const double alpha = ws.alpha[i];
    Sqdd = m.x * m.y.dot(ws.qdd) + m.y * m.x.dot(ws.qdd);
    Sqd = m.x * ws.yq[i] + m.y * ws.xq[i];
    // Hessian of alpha: H = e2 w^T + w e2^T - alpha e2 e2^T, w = -s b_c + c b_s.
    w = -s * m.b_c + c * m.b_s;
    Hqd = w * qd(kTheta2);
    Hqd(kTheta2) += w.dot(qd) - alpha * qd(kTheta2);
    G.noalias() += Sqdd * g.transpose();
    G.noalias() += Sqd * Hqd.transpose();
    const double half_qSq = ws.xq[i] * ws.yq[i];
    G.col(kTheta2).noalias() -= half_qSq * w;
    G.row(kTheta2).noalias() -= half_qSq * w.transpose();
    G(kTheta2, kTheta2) += half_qSq * alpha;
  }
  ws.llt.solve_in_place(G);
  J.block(n, 0, n, n) = -G;
  // Velocity block: d/dqd of (h + D qd).
  G = d.asDiagonal();
  for (size_t i = 0; i < terms.terms.size(); ++i) {
    const auto& m = terms.terms[i];
    const Vec& g = ws.grad[i];
    Sqd = m.x * ws.yq[i] + m.y * ws.xq[i];
    G.noalias() += Sqd * g.transpose();
    G.noalias() += ws.gq[i] * m.S;
    G.noalias() -= g * Sqd.transpose();
  }
  ws.llt.solve_in_place(G);
  J.block(n, n, n, n) = -G;
}

Linearization linearize(const ArmModel& model, const InertiaTerms& terms, const Eigen::Ref<const Vec>& q,
                        const Eigen::Ref<const Vec>& qd, const Vec2& tau) {
  ArmWorkspace ws(model);
  const int n = model.nq();
  FLEXARM_CHECK(forward_dynamics(model, terms, q, qd, tau, ws), "inertia matrix not positive definite");
  Linearization lin;
  lin.A.resize(2 * n, 2 * n);
  state_jacobian(model, terms, q, qd, ws, lin.A);
  lin.Bu = Mat::Zero(2 * n, 2);
  Mat S = Mat::Zero(n, 2);
  S(0, 0) = 1.0;
  S(1, 1) = 1.0;
  ws.llt.solve_in_place(S);
  lin.Bu.bottomRows(n) = S;
  lin.x0.resize(2 * n);
  lin.x0 << q, qd;
  lin.xdot0.resize(2 * n);
  lin.xdot0 << qd, ws.qdd;
  return lin;
}

double mechanical_energy(const ArmModel& model, const InertiaTerms& terms, const Eigen::Ref<const Vec>& q,
                         const Eigen::Ref<const Vec>& qd) {
  Mat B;
  mass_matrix(terms, q, B);
  return 0.5 * qd.dot(B * qd) + 0.5 * q.dot(model.stiffness().diagonal().cwiseProduct(q));
}

Vec locked_joint_frequencies_hz(const ArmModel& model, const InertiaTerms& terms, const Eigen::Ref<const Vec>& q) {
  Mat B;
  mass_matrix(terms, q, B);
  const int nd = model.nq() - 2;
  if (nd == 0) return Vec();
  Eigen::GeneralizedSelfAdjointEigenSolver<Mat> eig(model.stiffness().bottomRightCorner(nd, nd),
                                                    B.bottomRightCorner(nd, nd));
  FLEXARM_CHECK(eig.info() == Eigen::Success, "locked-joint eigenproblem failed");
  return eig.eigenvalues().cwiseMax(0.0).cwiseSqrt() / (2.0 * M_PI);
}

}  // namespace flexarm

namespace flexarm {

JointSpaceDynamics joint_space_dynamics(const ArmModel& model, const InertiaTerms& terms,
                                        const Eigen::Ref<const Vec>& q, const Eigen::Ref<const Vec>& qd,
                                        ArmWorkspace& ws) {
  const int n = model.nq(), nd = n - 2;
  mass_matrix(terms, q, ws.B);
  bias_forces(terms, q, qd, ws, ws.h);
  // n = h + K q + D qd (K, D diagonal)
  ws.rhs.noalias() = ws.h;
  ws.rhs.noalias() += model.stiffness().diagonal().cwiseProduct(q);
  ws.rhs.noalias() += model.damping().diagonal().cwiseProduct(qd);
  JointSpaceDynamics out;
  out.M = ws.B.topLeftCorner(2, 2);
  out.N = ws.rhs.head(2);
  if (nd > 0) {
    // Eliminate the deflection accelerations with the deflection rows: B_dd dd'' = -(B_dt th'' + n_d).
    FLEXARM_CHECK(ws.llt_dd.compute(ws.B.bottomRightCorner(nd, nd)), "deflection inertia block not positive definite");
    ws.X_dt = ws.B.bottomLeftCorner(nd, 2);
    ws.llt_dd.solve_in_place(ws.X_dt);  // B_dd^-1 B_dt
    out.M.noalias() -= ws.B.topRightCorner(2, nd) * ws.X_dt;
    out.N.noalias() -= ws.X_dt.transpose() * ws.rhs.tail(nd);
  }
  return out;
}

JointSpaceDynamics rigid_joint_dynamics(const ArmModel& model, const InertiaTerms& terms,
                                        const Eigen::Ref<const Vec>& q, const Eigen::Ref<const Vec>& qd,
                                        ArmWorkspace& ws) {
  const int n = model.nq();
  Vec qr = Vec::Zero(n), qdr = Vec::Zero(n);
  qr.head(2) = q.head(2);
  qdr.head(2) = qd.head(2);
  mass_matrix(terms, qr, ws.B);
  bias_forces(terms, qr, qdr, ws, ws.h);
  JointSpaceDynamics out;
  out.M = ws.B.topLeftCorner(2, 2);
  out.N = ws.h.head(2) + model.damping().diagonal().head(2).cwiseProduct(qd.head(2));
  return out;
}

InertiaTerms rigid_joint_terms(const InertiaTerms& terms) {
  InertiaTerms out;
  out.payload = terms.payload;
  out.B_const = terms.B_const.topLeftCorner(2, 2);
  for (const auto& m : terms.terms) {
    FLEXARM_CHECK(m.b_c.head(2).isZero(0.0) && m.b_s.head(2).isZero(0.0),
                  "rigid_joint_terms: an inertia term depends linearly on a joint angle");
    InertiaTerm r;
    r.a_c = m.a_c;
    r.a_s = m.a_s;
    r.b_c = m.b_c.head(2);
    r.b_s = m.b_s.head(2);
    r.x = m.x.head(2);
    r.y = m.y.head(2);
    r.S = m.S.topLeftCorner(2, 2);
    out.terms.push_back(std::move(r));
  }
  return out;
}

JointSpaceDynamics inverse_model(Inversion which, const ArmModel& model, const InertiaTerms& terms,
                                 const Eigen::Ref<const Vec>& q, const Eigen::Ref<const Vec>& qd, ArmWorkspace& ws) {
  return which == Inversion::kRigid ? rigid_joint_dynamics(model, terms, q, qd, ws)
                                    : joint_space_dynamics(model, terms, q, qd, ws);
}

}  // namespace flexarm
