#include "clic/factor/lidar_factor.h"

#include "clic/spline/rd_segment.h"
#include "clic/spline/so3_segment.h"

namespace clic::factor {

LidarPlaneFactor::LidarPlaneFactor(const Eigen::Vector3d& p_l, const Eigen::Vector3d& normal_w, double d_w, double u,
                                   double inv_dt, double sigma)
    : p_l_(p_l), n_(normal_w), d_(d_w), u_(u), inv_dt_(inv_dt), w_(1.0 / sigma) {}

bool LidarPlaneFactor::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  const spline::So3Segment<kOrder> rot(parameters, u_, inv_dt_);
  const spline::RdSegment<kOrder> pos(parameters + kOrder, u_, inv_dt_);
  const Eigen::Map<const Eigen::Quaterniond> q_il(parameters[2 * kOrder]);
  const Eigen::Map<const Eigen::Vector3d> t_il(parameters[2 * kOrder + 1]);
  spline::So3Jacobian<kOrder> J_rot;
  spline::RdJacobian<kOrder> J_pos;
  const bool want = jacobians != nullptr;
  const Eigen::Quaterniond R = rot.Rotation(want ? &J_rot : nullptr);
  const Eigen::Vector3d p = pos.Position(want ? &J_pos : nullptr);
  const Eigen::Vector3d p_i = q_il * p_l_ + t_il;
  const Eigen::Vector3d p_g = R * p_i + p;
  residuals[0] = w_ * (n_.dot(p_g) + d_);
  if (!want) return true;
  const Eigen::Matrix3d R_m = R.toRotationMatrix();
  const Eigen::Matrix<double, 1, 3> wn = w_ * n_.transpose();
  const Eigen::Matrix<double, 1, 3> dr_deps = -wn * R_m * so3::Hat(p_i);  // Eq. (41)
  for (int m = 0; m < kOrder; ++m) {
    const Eigen::Map<const Eigen::Quaterniond> q_m(parameters[m]);
    if (jacobians[m]) SetQuatJacobian<1>(Eigen::Quaterniond(q_m), (dr_deps * J_rot.d_knot[m]).eval(), jacobians[m]);
    if (jacobians[kOrder + m]) SetJacobian<1, 3>((J_pos.weight[m] * wn).eval(), jacobians[kOrder + m]);
  }
  if (jacobians[2 * kOrder]) {
    const Eigen::Matrix<double, 1, 3> d_ext = -wn * R_m * q_il.toRotationMatrix() * so3::Hat(p_l_);
    SetQuatJacobian<1>(Eigen::Quaterniond(q_il), d_ext, jacobians[2 * kOrder]);
  }
  if (jacobians[2 * kOrder + 1]) SetJacobian<1, 3>((wn * R_m).eval(), jacobians[2 * kOrder + 1]);
  return true;
}

}  // namespace clic::factor
