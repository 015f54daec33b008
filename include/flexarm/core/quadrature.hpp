#pragma once
/// @file Gauss–Legendre quadrature (Golub–Welsch), used for the modal integrals.
#include <vector>

namespace flexarm {

/// Nodes and weights of a rule on an interval.
struct QuadratureRule {
  std::vector<double> nodes;
  std::vector<double> weights;
};

/// Composite Gauss–Legendre rule on [a, b]: `panels` equal panels with `order` nodes each.
/// An order-k panel integrates polynomials of degree 2k-1 exactly.
QuadratureRule composite_gauss_legendre(double a, double b, int panels, int order);

}  // namespace flexarm
