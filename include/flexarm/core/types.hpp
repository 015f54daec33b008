#pragma once
/// @file Common linear-algebra aliases.
#include <Eigen/Dense>

namespace flexarm {
using Vec = Eigen::VectorXd;
using Mat = Eigen::MatrixXd;
using Vec2 = Eigen::Vector2d;
using Mat2 = Eigen::Matrix2d;
}  // namespace flexarm
