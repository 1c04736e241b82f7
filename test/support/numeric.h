#pragma once
/// Test helpers: seeded random states and central-difference Jacobians on R^n and SO(3).
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <functional>
#include <random>

#include "clic/lie/so3.h"

namespace clic::test {

inline Eigen::Vector3d RandomVector(std::mt19937& rng, double scale = 1.0) {
  std::normal_distribution<double> n(0.0, scale);
  return Eigen::Vector3d(n(rng), n(rng), n(rng));
}

inline Eigen::Quaterniond RandomRotation(std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::Quaterniond q(n(rng), n(rng), n(rng), n(rng));
  return q.normalized();
}

/// A rotation by exactly `angle` about a random axis.
inline Eigen::Vector3d RandomRotationVector(std::mt19937& rng, double angle) {
  return RandomVector(rng).normalized() * angle;
}

/// Central-difference Jacobian (rows x 3) of a vector function of a 3-vector perturbation.
template <int Rows>
Eigen::Matrix<double, Rows, 3> NumericJacobian3(
    const std::function<Eigen::Matrix<double, Rows, 1>(const Eigen::Vector3d&)>& f, double h = 1e-6) {
  Eigen::Matrix<double, Rows, 3> J;
  for (int k = 0; k < 3; ++k) {
    const Eigen::Vector3d d = Eigen::Vector3d::Unit(k) * h;
    J.col(k) = (f(d) - f(-d)) / (2.0 * h);
  }
  return J;
}

/// Largest absolute entry difference, scaled by max(1, largest entry of b).
template <typename A, typename B>
double RelativeError(const Eigen::MatrixBase<A>& a, const Eigen::MatrixBase<B>& b) {
  const double scale = std::max(1.0, b.cwiseAbs().maxCoeff());
  return (a - b).cwiseAbs().maxCoeff() / scale;
}

}  // namespace clic::test
