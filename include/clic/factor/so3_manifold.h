#pragma once
/// SO(3) as a ceres::Manifold: ambient = Eigen quaternion coefficients (x y z w), tangent = R^3,
/// right perturbation x (+) delta = x * Exp(delta) -- the convention of every spline Jacobian.
/// (Ceres' own EigenQuaternionManifold perturbs on the left, with half-angle tangents; mixing the
/// two would silently break the analytic Jacobians.)
#include <ceres/manifold.h>

#include "clic/lie/so3.h"

namespace clic {

class So3Manifold final : public ceres::Manifold {
 public:
  int AmbientSize() const override { return 4; }
  int TangentSize() const override { return 3; }

  /// x_plus_delta = x * Exp(delta).
  bool Plus(const double* x, const double* delta, double* x_plus_delta) const override {
    const Eigen::Map<const Eigen::Quaterniond> q(x);
    const Eigen::Map<const Eigen::Vector3d> d(delta);
    Eigen::Map<Eigen::Quaterniond> out(x_plus_delta);
    out = so3::Plus(Eigen::Quaterniond(q), d);
    return true;
  }

  /// d(x * Exp(delta))/d delta at delta = 0 (4x3, row-major, rows x y z w):
  /// 0.5 * [w I + hat(v); -v^T] for x = (v, w).
  bool PlusJacobian(const double* x, double* jacobian) const override {
    const Eigen::Map<const Eigen::Quaterniond> q(x);
    Eigen::Map<Eigen::Matrix<double, 4, 3, Eigen::RowMajor>> J(jacobian);
    J.topRows<3>() = 0.5 * (q.w() * Eigen::Matrix3d::Identity() + so3::Hat(q.vec()));
    J.bottomRows<1>() = -0.5 * q.vec().transpose();
    return true;
  }

  /// y_minus_x = Log(x^-1 * y), the shortest rotation.
  bool Minus(const double* y, const double* x, double* y_minus_x) const override {
    const Eigen::Map<const Eigen::Quaterniond> qy(y);
    const Eigen::Map<const Eigen::Quaterniond> qx(x);
    Eigen::Map<Eigen::Vector3d> out(y_minus_x);
    out = so3::Minus(Eigen::Quaterniond(qy), Eigen::Quaterniond(qx));
    return true;
  }

  /// d Log(x^-1 * y)/dy at y = x (3x4, row-major, columns x y z w): 2 * [w I - hat(v), -v].
  bool MinusJacobian(const double* x, double* jacobian) const override {
    const Eigen::Map<const Eigen::Quaterniond> q(x);
    // Derivation: vec(x^-1 y) = w_x v_y - w_y v_x - v_x x v_y, and dLog/dvec = 2 I at identity.
    Eigen::Map<Eigen::Matrix<double, 3, 4, Eigen::RowMajor>> J(jacobian);
    J.leftCols<3>() = 2.0 * (q.w() * Eigen::Matrix3d::Identity() - so3::Hat(q.vec()));
    J.rightCols<1>() = -2.0 * q.vec();
    return true;
  }
};

}  // namespace clic
