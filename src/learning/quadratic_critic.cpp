#include "flexarm/learning/quadratic_critic.hpp"

#include "flexarm/core/error.hpp"

namespace flexarm {

void quadratic_basis(const Eigen::Ref<const Vec>& x, Eigen::Ref<Vec> out) {
  const auto n = x.size();
  FLEXARM_CHECK(out.size() == n * (n + 1) / 2, "basis size mismatch");
  Eigen::Index k = 0;
  for (Eigen::Index i = 0; i < n; ++i)
    for (Eigen::Index j = i; j < n; ++j) out(k++) = x(i) * x(j);
}

Mat weights_to_matrix(const Vec& W, int n) {
  FLEXARM_CHECK(W.size() == quadratic_basis_size(n), "weights size mismatch");
  Mat P(n, n);
  Eigen::Index k = 0;
  for (int i = 0; i < n; ++i)
    for (int j = i; j < n; ++j) {
      const double w = W(k++);
      if (i == j) {
        P(i, i) = w;
      } else {
        P(i, j) = P(j, i) = 0.5 * w;
      }
    }
  return P;
}

Vec matrix_to_weights(const Mat& P) {
  const auto n = P.rows();
  Vec W(n * (n + 1) / 2);
  Eigen::Index k = 0;
  for (Eigen::Index i = 0; i < n; ++i)
    for (Eigen::Index j = i; j < n; ++j) W(k++) = i == j ? P(i, i) : P(i, j) + P(j, i);
  return W;
}

}  // namespace flexarm
