#include "flexarm/control/modal_lqr.hpp"

#include <cmath>

namespace flexarm {

ModalFeedforward::ModalFeedforward(const ArmModel& model) : model_(model), ws_(model) {
  const int nd = model.nq() - 2;
  if (nd > 0) kdd_.compute(model.stiffness().bottomRightCorner(nd, nd));
}

Vec2 ModalFeedforward::evaluate(const JointReference& ref, Vec& x_ref) {
  const int n = model_.nq(), nd = n - 2;
  Vec q = Vec::Zero(n), qd = Vec::Zero(n);
  q.head(2) = ref.pos;
  qd.head(2) = ref.vel;
  const auto js = rigid_joint_dynamics(model_, model_.nominal_inertia(), q, qd, ws_);  // leaves B(theta_d, 0) in ws_
  x_ref = Vec::Zero(2 * n);
  x_ref.head(2) = ref.pos;
  x_ref.segment(n, 2) = ref.vel;
  if (nd > 0) x_ref.segment(2, nd) = -kdd_.solve(ws_.B.block(2, 0, nd, 2) * ref.acc);
  return js.M * ref.acc + js.N;
}

double closed_loop_radius(const Mat& A, const Mat& B, const Mat& K, const StateEstimator& est) {
  if (est.ideal()) return spectral_radius(A - B * K);
  const auto n = A.rows();
  const Mat& C = est.sensors().C;
  const Mat& L = est.gain();
  const Mat I = Mat::Identity(n, n);
  // x^_k|k = (I - L C) p_k + L C x_k (noise-free), u_k = -K x^_k|k, p_k+1 = A0 x^_k|k + B0 u_k.
  const Mat F = est.model_A() - est.model_B() * K;
  Mat M(2 * n, 2 * n);
  M.topLeftCorner(n, n) = A - B * K * L * C;
  M.topRightCorner(n, n) = -B * K * (I - L * C);
  M.bottomLeftCorner(n, n) = F * L * C;
  M.bottomRightCorner(n, n) = F * (I - L * C);
  return spectral_radius(M);
}

ModalLqr::ModalLqr(const ArmModel& model, ArmLqr design, std::unique_ptr<StateEstimator> estimator)
    : model_(model), design_(std::move(design)), estimator_(std::move(estimator)), ff_(model) {}

void ModalLqr::reset() { estimator_->reset(); }

Vec2 ModalLqr::torque(double /*t*/, const Eigen::Ref<const Vec>& x, const JointReference& ref, double /*dt*/) {
  xhat_ = estimator_->update(x);
  const Vec2 tau_ff = ff_.evaluate(ref, x_ref_);
  const Vec2 tau = tau_ff - design_.K * (xhat_ - x_ref_);
  estimator_->predict(tau);
  return tau;
}

std::vector<std::string> ModalLqr::internal_names() const {
  std::vector<std::string> names{"est_tip1", "est_tip2", "est_err"};
  const auto meas = estimator_->measurement_names();
  names.insert(names.end(), meas.begin(), meas.end());
  return names;
}

void ModalLqr::internals(std::vector<double>& out) const {
  out.resize(3);
  if (xhat_.size() == 0) {
    out.assign(3, 0.0);
    estimator_->append_measurement(out);
    return;
  }
  const Vec2 w = model_.tip_deflections(xhat_.head(model_.nq()));
  out[0] = w(0);
  out[1] = w(1);
  // RMS over states of the estimation error in LQR scales (0 for the ideal estimator).
  const Vec& e = estimator_->error();
  out[2] = std::sqrt(e.cwiseQuotient(design_.weights.x_scale).squaredNorm() / static_cast<double>(e.size()));
  estimator_->append_measurement(out);
}

}  // namespace flexarm
