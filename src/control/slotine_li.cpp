#include "flexarm/control/slotine_li.hpp"

namespace flexarm {

SlotineLiAdaptive::SlotineLiAdaptive(const ArmModel& model, const Vec2& lambda, const Vec2& kd, const Vec2& gamma)
    : model_(model),
      base_(rigid_joint_terms(model.inertia_terms({0.0, 0.0}))),
      unit_mass_(rigid_joint_terms(model.inertia_terms({1.0, 0.0}))),
      unit_inertia_(rigid_joint_terms(model.inertia_terms({0.0, 1.0}))),
      lambda_(lambda),
      gamma_(gamma) {
  ArmWorkspace ws(model);
  const Vec zero = Vec::Zero(model.nq());
  const Mat2 M0 = joint_space_dynamics(model, model.nominal_inertia(), zero, zero, ws).M;
  KD_ = kd.asDiagonal() * M0;
  KD_ = 0.5 * (KD_ + KD_.transpose()).eval();  // symmetric part (kd equal on both joints keeps it exact)
  reset();
}

void SlotineLiAdaptive::reset() {
  a_hat_ << model_.params().payload.mass, model_.params().payload.inertia;
  s_.setZero();
}

void SlotineLiAdaptive::regressor(const Eigen::Ref<const Vec>& q, const Eigen::Ref<const Vec>& qd, const Vec2& qdr,
                                  const Vec2& qddr, Mat2& Y, Vec2& known) const {
  // Rigid-link evaluation (deflections and their rates zero): the joint blocks, from the terms restricted
  // to the joints (rigid_joint_terms).
  const Vec2 theta = q.head(2), thetad = qd.head(2);
  Mat B0, Bm, BJ, C0, Cm, CJ;
  mass_matrix(base_, theta, B0);
  mass_matrix(unit_mass_, theta, Bm);
  mass_matrix(unit_inertia_, theta, BJ);
  coriolis_matrix(base_, theta, thetad, C0);
  coriolis_matrix(unit_mass_, theta, thetad, Cm);
  coriolis_matrix(unit_inertia_, theta, thetad, CJ);
  const Mat2 b0 = B0, c0 = C0;
  const Mat2 bm = Bm - b0, cm = Cm - c0;
  const Mat2 bj = BJ - b0, cj = CJ - c0;
  Y.col(0) = bm * qddr + cm * qdr;
  Y.col(1) = bj * qddr + cj * qdr;
  known = b0 * qddr + c0 * qdr;
}

Vec2 SlotineLiAdaptive::torque(double /*t*/, const Eigen::Ref<const Vec>& x, const JointReference& ref, double dt) {
  const int n = model_.nq();
  const auto q = x.head(n), qd = x.tail(n);
  const Vec2 e = ref.pos - q.head(2), ed = ref.vel - qd.head(2);
  const Vec2 qdr = ref.vel + lambda_.cwiseProduct(e);
  const Vec2 qddr = ref.acc + lambda_.cwiseProduct(ed);
  s_ = ed + lambda_.cwiseProduct(e);
  Mat2 Y;
  Vec2 known;
  regressor(q, qd, qdr, qddr, Y, known);
  const Vec2 tau = known + Y * a_hat_ + KD_ * s_;
  a_hat_ += dt * gamma_.cwiseProduct(Y.transpose() * s_);  // explicit Euler over the hold
  return tau;
}

void SlotineLiAdaptive::internals(std::vector<double>& out) const { out = {a_hat_(0), a_hat_(1), s_(0), s_(1)}; }

}  // namespace flexarm
