#include "solvers/scaled_jacobian.hpp"

#include <algorithm>

#include <Eigen/QR>
#include <Eigen/SVD>


namespace flexarm::solvers {

ScaledJacobian analyse_jacobian(const Mat& J) {
  ScaledJacobian a;
  const auto P = J.cols();
  a.scale = J.colwise().norm().transpose().cwiseMax(1e-300);
  const Mat Js = J * a.scale.cwiseInverse().asDiagonal();
  const Eigen::HouseholderQR<Mat> qr(Js);
  const Mat R = qr.matrixQR().topRows(P).triangularView<Eigen::Upper>();
  const Eigen::JacobiSVD<Mat> svd(R, Eigen::ComputeFullV);
  a.singular = svd.singularValues();
  a.V = svd.matrixV();
  a.condition = a.singular(0) / std::max(a.singular(P - 1), 1e-300);
  return a;
}

int ScaledJacobian::deficiency(double tol) const {
  int d = 0;
  for (Eigen::Index i = 0; i < singular.size(); ++i) d += singular(i) <= tol * singular(0) ? 1 : 0;
  return d;
}

Mat ScaledJacobian::covariance(double sigma) const {
  const Mat inv = V * singular.cwiseAbs2().cwiseInverse().asDiagonal() * V.transpose();
  return sigma * sigma * scale.cwiseInverse().asDiagonal() * inv * scale.cwiseInverse().asDiagonal();
}

}  // namespace flexarm::solvers
