#include "flexarm/core/quadrature.hpp"

#include <cmath>

#include <Eigen/Eigenvalues>

#include "flexarm/core/error.hpp"

namespace flexarm {

QuadratureRule composite_gauss_legendre(double a, double b, int panels, int order) {
  FLEXARM_CHECK(panels >= 1 && order >= 1 && b > a, "bad quadrature request");
  // Golub–Welsch: the nodes are the eigenvalues of the Jacobi matrix of the Legendre recurrence,
  // the weights 2 * (first eigenvector component)^2.
  Eigen::MatrixXd jacobi = Eigen::MatrixXd::Zero(order, order);
  for (int k = 1; k < order; ++k) {
    const double beta = k / std::sqrt(4.0 * k * k - 1.0);
    jacobi(k, k - 1) = beta;
    jacobi(k - 1, k) = beta;
  }
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(jacobi);
  QuadratureRule rule;
  rule.nodes.reserve(static_cast<size_t>(panels * order));
  rule.weights.reserve(static_cast<size_t>(panels * order));
  const double h = (b - a) / panels;
  for (int p = 0; p < panels; ++p) {
    const double lo = a + p * h;
    for (int k = 0; k < order; ++k) {
      const double v0 = eig.eigenvectors()(0, k);
      rule.nodes.push_back(lo + 0.5 * h * (eig.eigenvalues()(k) + 1.0));
      rule.weights.push_back(0.5 * h * 2.0 * v0 * v0);
    }
  }
  return rule;
}

}  // namespace flexarm
