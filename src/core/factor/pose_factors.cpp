#include "clic/factor/pose_factors.h"

#include "clic/spline/rd_segment.h"
#include "clic/spline/so3_segment.h"

namespace clic::factor {
namespace {

using Mat63 = Eigen::Matrix<double, 6, 3>;

/// Gathers the N knot pointers of segment s from a union-ordered parameter array.
void Gather(double const* const* blocks, const KnotUnion& knots, int64_t segment, const double** out) {
  for (int m = 0; m < kOrder; ++m) out[m] = blocks[knots.Local(segment, m)];
}

}  // namespace

VelocityFactor::VelocityFactor(const Eigen::Vector3d& v_w, double u, double inv_dt, double sigma)
    : v_(v_w), u_(u), inv_dt_(inv_dt), w_(1.0 / sigma) {}

bool VelocityFactor::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  const spline::RdSegment<kOrder> pos(parameters, u_, inv_dt_);
  spline::RdJacobian<kOrder> J;
  const Eigen::Vector3d v = pos.Velocity(jacobians ? &J : nullptr);
  Eigen::Map<Eigen::Vector3d> residual_out(residuals);
  residual_out = w_ * (v_ - v);  // Eq. (25)
  if (!jacobians) return true;
  for (int m = 0; m < kOrder; ++m) {
    if (jacobians[m]) SetJacobian<3, 3>((-w_ * J.weight[m] * Eigen::Matrix3d::Identity()).eval(), jacobians[m]);
  }
  return true;
}

AbsolutePoseFactor::AbsolutePoseFactor(const Eigen::Quaterniond& q_w_b, const Eigen::Vector3d& p_w_b, double u,
                                       double inv_dt, const Matrix6d& sqrt_info)
    : q_(q_w_b.normalized()), p_(p_w_b), u_(u), inv_dt_(inv_dt), sqrt_info_(sqrt_info) {}

bool AbsolutePoseFactor::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  const spline::So3Segment<kOrder> rot(parameters, u_, inv_dt_);
  const spline::RdSegment<kOrder> pos(parameters + kOrder, u_, inv_dt_);
  spline::So3Jacobian<kOrder> J_rot;
  spline::RdJacobian<kOrder> J_pos;
  const Eigen::Quaterniond R = rot.Rotation(jacobians ? &J_rot : nullptr);
  const Eigen::Vector3d p = pos.Position(jacobians ? &J_pos : nullptr);
  Eigen::Matrix<double, 6, 1> e;
  e.head<3>() = so3::Minus(R, q_);
  e.tail<3>() = p - p_;
  Eigen::Map<Eigen::Matrix<double, 6, 1>> residual_out(residuals);
  residual_out = sqrt_info_ * e;
  if (!jacobians) return true;
  const Eigen::Matrix3d jr_inv = so3::RightJacobianInverse(e.head<3>().eval());
  for (int m = 0; m < kOrder; ++m) {
    if (jacobians[m]) {
      const Mat63 J = sqrt_info_.leftCols<3>() * jr_inv * J_rot.d_knot[m];
      SetQuatJacobian<6>(Eigen::Quaterniond(Eigen::Map<const Eigen::Quaterniond>(parameters[m])), J, jacobians[m]);
    }
    if (jacobians[kOrder + m]) SetJacobian<6, 3>((sqrt_info_.rightCols<3>() * J_pos.weight[m]).eval(), jacobians[kOrder + m]);
  }
  return true;
}

RelativePoseFactor::RelativePoseFactor(int64_t segment_a, double u_a, int64_t segment_b, double u_b, double inv_dt,
                                       const Eigen::Quaterniond& dq_a_b, const Eigen::Vector3d& dp_a_b,
                                       const Matrix6d& sqrt_info)
    : knots_({segment_a, segment_b}),
      seg_{segment_a, segment_b},
      u_{u_a, u_b},
      inv_dt_(inv_dt),
      dq_(dq_a_b.normalized()),
      dp_(dp_a_b),
      sqrt_info_(sqrt_info) {
  set_num_residuals(6);
  for (int k = 0; k < knots_.Size(); ++k) mutable_parameter_block_sizes()->push_back(4);
  for (int k = 0; k < knots_.Size(); ++k) mutable_parameter_block_sizes()->push_back(3);
}

bool RelativePoseFactor::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  const int n = knots_.Size();
  Eigen::Quaterniond R[2];
  Eigen::Vector3d p[2];
  spline::So3Jacobian<kOrder> J_rot[2];
  spline::RdJacobian<kOrder> J_pos[2];
  for (int k = 0; k < 2; ++k) {
    const double* rot_knots[kOrder];
    const double* pos_knots[kOrder];
    Gather(parameters, knots_, seg_[k], rot_knots);
    Gather(parameters + n, knots_, seg_[k], pos_knots);
    R[k] = spline::So3Segment<kOrder>(rot_knots, u_[k], inv_dt_).Rotation(jacobians ? &J_rot[k] : nullptr);
    p[k] = spline::RdSegment<kOrder>(pos_knots, u_[k], inv_dt_).Position(jacobians ? &J_pos[k] : nullptr);
  }
  const Eigen::Matrix3d Ra_t = R[0].toRotationMatrix().transpose();
  const Eigen::Vector3d dp_est = Ra_t * (p[1] - p[0]);
  Eigen::Matrix<double, 6, 1> e;
  e.head<3>() = so3::Log(Eigen::Quaterniond(dq_.conjugate() * R[0].conjugate() * R[1]));
  e.tail<3>() = dp_est - dp_;
  Eigen::Map<Eigen::Matrix<double, 6, 1>> residual_out(residuals);
  residual_out = sqrt_info_ * e;
  if (!jacobians) return true;
  const Eigen::Matrix3d jr_inv = so3::RightJacobianInverse(e.head<3>().eval());
  // Tangent Jacobians w.r.t. the output rotations / positions of both times.
  Mat63 d_eps[2], d_pos[2];
  d_eps[1] << jr_inv, Eigen::Matrix3d::Zero();
  d_eps[0] << -jr_inv * (R[1].conjugate() * R[0]).toRotationMatrix(), so3::Hat(dp_est);
  d_pos[1] << Eigen::Matrix3d::Zero(), Ra_t;
  d_pos[0] << Eigen::Matrix3d::Zero(), -Ra_t;
  std::vector<Mat63> J_r(n, Mat63::Zero()), J_p(n, Mat63::Zero());
  for (int k = 0; k < 2; ++k) {
    for (int m = 0; m < kOrder; ++m) {
      const int i = knots_.Local(seg_[k], m);
      J_r[i] += sqrt_info_ * d_eps[k] * J_rot[k].d_knot[m];
      J_p[i] += sqrt_info_ * d_pos[k] * J_pos[k].weight[m];
    }
  }
  for (int i = 0; i < n; ++i) {
    if (jacobians[i]) {
      SetQuatJacobian<6>(Eigen::Quaterniond(Eigen::Map<const Eigen::Quaterniond>(parameters[i])), J_r[i], jacobians[i]);
    }
    if (jacobians[n + i]) SetJacobian<6, 3>(J_p[i], jacobians[n + i]);
  }
  return true;
}

AngularVelocityFactor::AngularVelocityFactor(const Eigen::Vector3d& w_b, double u, double inv_dt, double sigma)
    : w_(w_b), u_(u), inv_dt_(inv_dt), weight_(1.0 / sigma) {}

bool AngularVelocityFactor::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  const spline::So3Segment<kOrder> rot(parameters, u_, inv_dt_);
  spline::So3Jacobian<kOrder> J;
  const Eigen::Vector3d w = rot.AngularVelocity(jacobians ? &J : nullptr);
  Eigen::Map<Eigen::Vector3d> residual_out(residuals);
  residual_out = weight_ * (w - w_);
  if (!jacobians) return true;
  for (int m = 0; m < kOrder; ++m) {
    if (!jacobians[m]) continue;
    const Eigen::Matrix3d J_m = weight_ * J.d_knot[m];
    SetQuatJacobian<3>(Eigen::Quaterniond(Eigen::Map<const Eigen::Quaterniond>(parameters[m])), J_m, jacobians[m]);
  }
  return true;
}

BodyVelocityFactor::BodyVelocityFactor(const Eigen::Vector3d& v_b, double u, double inv_dt, double sigma)
    : v_(v_b), u_(u), inv_dt_(inv_dt), weight_(1.0 / sigma) {}

bool BodyVelocityFactor::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  const spline::So3Segment<kOrder> rot(parameters, u_, inv_dt_);
  const spline::RdSegment<kOrder> pos(parameters + kOrder, u_, inv_dt_);
  spline::So3Jacobian<kOrder> J_rot;
  spline::RdJacobian<kOrder> J_vel;
  const Eigen::Quaterniond R = rot.Rotation(jacobians ? &J_rot : nullptr);
  const Eigen::Vector3d v = pos.Velocity(jacobians ? &J_vel : nullptr);
  const Eigen::Matrix3d Rt = R.toRotationMatrix().transpose();
  const Eigen::Vector3d v_b = Rt * v;
  Eigen::Map<Eigen::Vector3d> residual_out(residuals);
  residual_out = weight_ * (v_b - v_);
  if (!jacobians) return true;
  const Eigen::Matrix3d dr_deps = weight_ * so3::Hat(v_b);
  for (int m = 0; m < kOrder; ++m) {
    if (jacobians[m]) {
      const Eigen::Matrix3d J_m = dr_deps * J_rot.d_knot[m];
      SetQuatJacobian<3>(Eigen::Quaterniond(Eigen::Map<const Eigen::Quaterniond>(parameters[m])), J_m, jacobians[m]);
    }
    if (jacobians[kOrder + m]) SetJacobian<3, 3>((weight_ * J_vel.weight[m] * Rt).eval(), jacobians[kOrder + m]);
  }
  return true;
}

PoseGraphEdgeFactor::PoseGraphEdgeFactor(const Eigen::Quaterniond& dq_i_j, const Eigen::Vector3d& dp_i_j,
                                         const Matrix6d& sqrt_info)
    : dq_(dq_i_j.normalized()), dp_(dp_i_j), sqrt_info_(sqrt_info) {}

bool PoseGraphEdgeFactor::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  const Eigen::Map<const Eigen::Quaterniond> q_i(parameters[0]), q_j(parameters[2]);
  const Eigen::Map<const Eigen::Vector3d> p_i(parameters[1]), p_j(parameters[3]);
  const Eigen::Matrix3d Ri_t = q_i.toRotationMatrix().transpose();
  const Eigen::Vector3d dp_est = Ri_t * (p_j - p_i);
  Eigen::Matrix<double, 6, 1> e;
  e.head<3>() = so3::Log(Eigen::Quaterniond(dq_.conjugate() * q_i.conjugate() * q_j));
  e.tail<3>() = dp_est - dp_;
  Eigen::Map<Eigen::Matrix<double, 6, 1>> residual_out(residuals);
  residual_out = sqrt_info_ * e;
  if (!jacobians) return true;
  const Eigen::Matrix3d jr_inv = so3::RightJacobianInverse(e.head<3>().eval());
  if (jacobians[0]) {
    Mat63 J;
    J << -jr_inv * (q_j.conjugate() * q_i).toRotationMatrix(), so3::Hat(dp_est);
    SetQuatJacobian<6>(Eigen::Quaterniond(q_i), (sqrt_info_ * J).eval(), jacobians[0]);
  }
  if (jacobians[1]) SetJacobian<6, 3>((-sqrt_info_.rightCols<3>() * Ri_t).eval(), jacobians[1]);
  if (jacobians[2]) SetQuatJacobian<6>(Eigen::Quaterniond(q_j), (sqrt_info_.leftCols<3>() * jr_inv).eval(), jacobians[2]);
  if (jacobians[3]) SetJacobian<6, 3>((sqrt_info_.rightCols<3>() * Ri_t).eval(), jacobians[3]);
  return true;
}

}  // namespace clic::factor
