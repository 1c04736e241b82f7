#include "clic/factor/imu_factor.h"

#include <cmath>

#include "clic/spline/rd_segment.h"
#include "clic/spline/so3_segment.h"

namespace clic::factor {

Eigen::Vector3d TiltedGravity(const Eigen::Vector3d& g0, const double* theta, Eigen::Matrix<double, 3, 2>* d_theta) {
  const Eigen::Vector3d phi(theta[0], theta[1], 0.0);
  const Eigen::Matrix3d R = so3::Exp(phi).toRotationMatrix();
  if (d_theta) *d_theta = (-R * so3::Hat(g0) * so3::RightJacobian(phi)).leftCols<2>();
  return R * g0;
}

ImuNoise ImuNoise::FromDensities(double gyro_density, double accel_density, double rate_hz) {
  ImuNoise n;
  n.gyro_sigma = gyro_density * std::sqrt(rate_hz);
  n.accel_sigma = accel_density * std::sqrt(rate_hz);
  return n;
}

ImuFactor::ImuFactor(const SplineTime& time, double dt_ns, const Eigen::Vector3d& gyro, const Eigen::Vector3d& accel,
                     const Eigen::Vector3d& gravity_w, const ImuNoise& noise)
    : time_(time),
      dt_ns_(dt_ns),
      gyro_(gyro),
      accel_(accel),
      gravity_(gravity_w),
      w_g_(1.0 / noise.gyro_sigma),
      w_a_(1.0 / noise.accel_sigma) {}

bool ImuFactor::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  const double t_i = parameters[2 * kOrder + 2][0];
  const double u = time_.U(t_i, dt_ns_);
  const double inv_dt = 1e9 / dt_ns_;
  const spline::So3Segment<kOrder> rot(parameters, u, inv_dt);
  const spline::RdSegment<kOrder> pos(parameters + kOrder, u, inv_dt);
  const Eigen::Map<const Eigen::Vector3d> bg(parameters[2 * kOrder]);
  const Eigen::Map<const Eigen::Vector3d> ba(parameters[2 * kOrder + 1]);
  const bool want = jacobians != nullptr;
  Eigen::Matrix<double, 3, 2> dg_dtheta;
  const Eigen::Vector3d g = TiltedGravity(gravity_, parameters[2 * kOrder + 3], want ? &dg_dtheta : nullptr);
  spline::So3Jacobian<kOrder> J_rot, J_w;
  spline::RdJacobian<kOrder> J_acc;
  const Eigen::Quaterniond R = rot.Rotation(want ? &J_rot : nullptr);
  const Eigen::Vector3d w = rot.AngularVelocity(want ? &J_w : nullptr);
  const Eigen::Vector3d a = pos.Acceleration(want ? &J_acc : nullptr);
  const Eigen::Matrix3d Rt = R.toRotationMatrix().transpose();
  const Eigen::Vector3d f = Rt * (a - g);  // Eq. (9)
  Eigen::Map<Eigen::Matrix<double, 6, 1>> r(residuals);
  r.head<3>() = w_g_ * (w + bg - gyro_);
  r.tail<3>() = w_a_ * (f + ba - accel_);
  if (!want) return true;
  const Eigen::Matrix3d df_deps = so3::Hat(f);  // Eq. (34)
  for (int m = 0; m < kOrder; ++m) {
    if (jacobians[m]) {
      Eigen::Matrix<double, 6, 3> J;
      J.topRows<3>() = w_g_ * J_w.d_knot[m];
      J.bottomRows<3>() = w_a_ * df_deps * J_rot.d_knot[m];
      SetQuatJacobian<6>(Eigen::Quaterniond(Eigen::Map<const Eigen::Quaterniond>(parameters[m])), J, jacobians[m]);
    }
    if (jacobians[kOrder + m]) {
      Eigen::Matrix<double, 6, 3> J;
      J.topRows<3>().setZero();
      J.bottomRows<3>() = w_a_ * J_acc.weight[m] * Rt;  // Eq. (35)
      SetJacobian<6, 3>(J, jacobians[kOrder + m]);
    }
  }
  Eigen::Matrix<double, 6, 3> J_bg = Eigen::Matrix<double, 6, 3>::Zero(), J_ba = J_bg;
  J_bg.topRows<3>() = w_g_ * Eigen::Matrix3d::Identity();
  J_ba.bottomRows<3>() = w_a_ * Eigen::Matrix3d::Identity();
  if (jacobians[2 * kOrder]) SetJacobian<6, 3>(J_bg, jacobians[2 * kOrder]);
  if (jacobians[2 * kOrder + 1]) SetJacobian<6, 3>(J_ba, jacobians[2 * kOrder + 1]);
  if (jacobians[2 * kOrder + 2]) {
    // Eq. (33): the time derivatives of the measurement model at tau.
    const Eigen::Vector3d dw = rot.AngularAcceleration();
    const Eigen::Vector3d jerk = pos.Jerk();
    Eigen::Matrix<double, 6, 1> J;
    J.head<3>() = w_g_ * dw;
    J.tail<3>() = w_a_ * (-w.cross(f) + Rt * jerk);
    SetJacobian<6, 1>(J, jacobians[2 * kOrder + 2]);
  }
  if (jacobians[2 * kOrder + 3]) {
    Eigen::Matrix<double, 6, 2> J = Eigen::Matrix<double, 6, 2>::Zero();
    J.bottomRows<3>() = -w_a_ * Rt * dg_dtheta;
    SetJacobian<6, 2>(J, jacobians[2 * kOrder + 3]);
  }
  return true;
}

BiasRandomWalkFactor::BiasRandomWalkFactor(double gyro_walk, double accel_walk, double dt_s)
    : w_g_(1.0 / (gyro_walk * std::sqrt(dt_s))), w_a_(1.0 / (accel_walk * std::sqrt(dt_s))) {}

bool BiasRandomWalkFactor::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  const Eigen::Map<const Eigen::Vector3d> bg0(parameters[0]), ba0(parameters[1]), bg1(parameters[2]), ba1(parameters[3]);
  Eigen::Map<Eigen::Matrix<double, 6, 1>> r(residuals);
  r.head<3>() = w_g_ * (bg1 - bg0);  // Eq. (19)
  r.tail<3>() = w_a_ * (ba1 - ba0);
  if (!jacobians) return true;
  const double weights[4] = {-w_g_, -w_a_, w_g_, w_a_};
  for (int k = 0; k < 4; ++k) {
    if (!jacobians[k]) continue;
    Eigen::Matrix<double, 6, 3> J = Eigen::Matrix<double, 6, 3>::Zero();
    J.block<3, 3>(k % 2 == 0 ? 0 : 3, 0) = weights[k] * Eigen::Matrix3d::Identity();  // Eq. (37)
    SetJacobian<6, 3>(J, jacobians[k]);
  }
  return true;
}

}  // namespace clic::factor
