#include "clic/factor/lidar_factor.h"

#include <cmath>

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

LidarSegmentFactor::LidarSegmentFactor(std::vector<Point> points, double inv_dt, double sigma, const LossOptions& loss)
    : points_(std::move(points)), inv_dt_(inv_dt), w_(1.0 / sigma) {
  ceres::LossFunction* l = nullptr;
  std::string error;
  MakeLoss(loss, &l, &error);
  loss_.reset(l);
  set_num_residuals(static_cast<int>(points_.size()));
  for (int size : {4, 4, 4, 4, 3, 3, 3, 3, 4, 3}) mutable_parameter_block_sizes()->push_back(size);
}

bool LidarSegmentFactor::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  const bool want = jacobians != nullptr;
  const spline::So3SegmentKnots<kOrder> knots(parameters, want);
  const Eigen::Map<const Eigen::Quaterniond> q_il(parameters[2 * kOrder]);
  const Eigen::Map<const Eigen::Vector3d> t_il(parameters[2 * kOrder + 1]);
  const Eigen::Matrix3d R_il = q_il.toRotationMatrix();
  const int rows = static_cast<int>(points_.size());
  using RowJ = Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, 4, Eigen::RowMajor>>;
  using RowJ3 = Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>>;
  Eigen::Matrix<double, 4, 3> P[kOrder + 1];  // PlusJacobians of the 4 knots and the extrinsic
  if (want) {
    for (int m = 0; m < kOrder; ++m) P[m] = 4.0 * QuatPlusJacobian(Eigen::Quaterniond(Eigen::Map<const Eigen::Quaterniond>(parameters[m])));
    P[kOrder] = 4.0 * QuatPlusJacobian(Eigen::Quaterniond(q_il));
  }
  for (int i = 0; i < rows; ++i) {
    const Point& pt = points_[i];
    const spline::So3Segment<kOrder> rot(knots, pt.u, inv_dt_);
    const spline::RdSegment<kOrder> pos(parameters + kOrder, pt.u, inv_dt_);
    spline::So3Jacobian<kOrder> J_rot;
    spline::RdJacobian<kOrder> J_pos;
    const Eigen::Quaterniond R = rot.Rotation(want ? &J_rot : nullptr);
    const Eigen::Vector3d p_i = R_il * pt.p_l + t_il;
    const double r = w_ * (pt.normal_w.dot(R * p_i + pos.Position(want ? &J_pos : nullptr)) + pt.d_w);
    // Robust loss folded into the row.
    double scale = 1.0;
    if (loss_) {
      double rho[3];
      loss_->Evaluate(r * r, rho);
      const double r_robust = std::copysign(std::sqrt(rho[0]), r);
      scale = std::abs(r) > 1e-12 ? rho[1] * r / r_robust : std::sqrt(rho[1]);
      residuals[i] = r_robust;
    } else {
      residuals[i] = r;
    }
    if (!want) continue;
    const Eigen::Matrix3d R_m = R.toRotationMatrix();
    const Eigen::Matrix<double, 1, 3> wn = (scale * w_) * pt.normal_w.transpose();
    const Eigen::Matrix<double, 1, 3> dr_deps = -wn * R_m * so3::Hat(p_i);
    for (int m = 0; m < kOrder; ++m) {
      if (jacobians[m]) RowJ(jacobians[m], rows, 4).row(i) = dr_deps * J_rot.d_knot[m] * P[m].transpose();
      if (jacobians[kOrder + m]) RowJ3(jacobians[kOrder + m], rows, 3).row(i) = J_pos.weight[m] * wn;
    }
    if (jacobians[2 * kOrder]) {
      RowJ(jacobians[2 * kOrder], rows, 4).row(i) = -wn * R_m * R_il * so3::Hat(pt.p_l) * P[kOrder].transpose();
    }
    if (jacobians[2 * kOrder + 1]) RowJ3(jacobians[2 * kOrder + 1], rows, 3).row(i) = wn * R_m;
  }
  return true;
}

}  // namespace clic::factor
