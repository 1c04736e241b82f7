#include "clic/factor/visual_factor.h"

#include "clic/spline/rd_segment.h"
#include "clic/spline/so3_segment.h"

namespace clic::factor {
namespace {

using Mat23 = Eigen::Matrix<double, 2, 3>;

/// One frame's IMU pose (and, when asked, its rates) with the Jacobians w.r.t. its knots.
struct FrameState {
  Eigen::Quaterniond q;
  Eigen::Matrix3d R;
  Eigen::Vector3d p, w, v;
  spline::So3Jacobian<kOrder> J_rot;
  spline::RdJacobian<kOrder> J_pos;
};

FrameState EvalFrame(double const* const* parameters, const KnotUnion& knots, int64_t segment, double u,
                     double inv_dt, bool jac, bool rates) {
  const int n = knots.Size();
  const double* rot_knots[kOrder];
  const double* pos_knots[kOrder];
  for (int m = 0; m < kOrder; ++m) {
    rot_knots[m] = parameters[knots.Local(segment, m)];
    pos_knots[m] = parameters[n + knots.Local(segment, m)];
  }
  const spline::So3Segment<kOrder> rot(rot_knots, u, inv_dt);
  const spline::RdSegment<kOrder> pos(pos_knots, u, inv_dt);
  FrameState s;
  s.q = rot.Rotation(jac ? &s.J_rot : nullptr);
  s.R = s.q.toRotationMatrix();
  s.p = pos.Position(jac ? &s.J_pos : nullptr);
  if (rates) {
    s.w = rot.AngularVelocity();
    s.v = pos.Velocity();
  }
  return s;
}

}  // namespace

ReprojectionFactor::ReprojectionFactor(const SplineTime& anchor, const SplineTime& target, double dt_ns,
                                       const Eigen::Vector3d& bearing_a, const Eigen::Vector2d& uv_b,
                                       std::shared_ptr<const visual::CameraModel> camera, double sigma_px)
    : time_{anchor, target},
      dt_ns_(dt_ns),
      knots_({anchor.segment, target.segment}),
      f_a_(bearing_a.normalized()),
      z_b_(uv_b),
      camera_(std::move(camera)),
      w_(1.0 / sigma_px) {
  set_num_residuals(2);
  for (int k = 0; k < knots_.Size(); ++k) mutable_parameter_block_sizes()->push_back(4);
  for (int k = 0; k < knots_.Size(); ++k) mutable_parameter_block_sizes()->push_back(3);
  for (int size : {4, 3, 1, 1}) mutable_parameter_block_sizes()->push_back(size);
}

bool ReprojectionFactor::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  const int n = knots_.Size();
  const Eigen::Map<const Eigen::Quaterniond> q_ic(parameters[2 * n]);
  const Eigen::Map<const Eigen::Vector3d> t_ic(parameters[2 * n + 1]);
  const double rho = parameters[2 * n + 2][0];
  const double t_c = parameters[2 * n + 3][0];
  const double inv_dt = 1e9 / dt_ns_;
  const bool jac = jacobians != nullptr;
  const bool rates = jac && jacobians[2 * n + 3] != nullptr;
  // A frame's knot Jacobians only when one of its knots is asked for (held frames are common).
  bool knot_jac[2] = {false, false};
  for (int k = 0; jac && k < 2; ++k) {
    for (int m = 0; m < kOrder; ++m) {
      const int i = knots_.Local(time_[k].segment, m);
      knot_jac[k] = knot_jac[k] || jacobians[i] != nullptr || jacobians[n + i] != nullptr;
    }
  }
  const FrameState a =
      EvalFrame(parameters, knots_, time_[0].segment, time_[0].U(t_c, dt_ns_), inv_dt, knot_jac[0], rates);
  const FrameState b =
      EvalFrame(parameters, knots_, time_[1].segment, time_[1].U(t_c, dt_ns_), inv_dt, knot_jac[1], rates);
  const Eigen::Matrix3d R_ic = q_ic.toRotationMatrix();
  const Eigen::Vector3d x_ca = f_a_ / rho;
  const Eigen::Vector3d q = R_ic * x_ca + t_ic;  // the landmark in the anchor IMU frame
  const Eigen::Vector3d x_g = a.R * q + a.p;      // Eq. (20)
  const Eigen::Vector3d y_b = b.R.transpose() * (x_g - b.p);
  const Eigen::Vector3d x_cb = R_ic.transpose() * (y_b - t_ic);
  Eigen::Vector2d uv;
  Mat23 J_pi;
  if (!camera_->Project(x_cb, &uv, jac ? &J_pi : nullptr)) return false;
  Eigen::Map<Eigen::Vector2d> residual_out(residuals);
  residual_out = w_ * (uv - z_b_);  // Eq. (21), in pixels
  if (!jac) return true;
  const Mat23 A = w_ * J_pi * R_ic.transpose();  // d r / d y_b
  const Mat23 B = A * b.R.transpose();            // d r / d x_G
  const Mat23 d_eps[2] = {-B * a.R * so3::Hat(q), A * so3::Hat(y_b)};
  const Mat23 d_pos[2] = {B, -B};
  Mat23 J_r[2 * kOrder], J_p[2 * kOrder];  // n <= 2 kOrder knots
  for (int i = 0; i < n; ++i) J_r[i].setZero(), J_p[i].setZero();
  const FrameState* frames[2] = {&a, &b};
  for (int k = 0; k < 2; ++k) {
    if (!knot_jac[k]) continue;
    for (int m = 0; m < kOrder; ++m) {
      const int i = knots_.Local(time_[k].segment, m);
      J_r[i] += d_eps[k] * frames[k]->J_rot.d_knot[m];
      J_p[i] += d_pos[k] * frames[k]->J_pos.weight[m];
    }
  }
  for (int i = 0; i < n; ++i) {
    if (jacobians[i]) {
      SetQuatJacobian<2>(Eigen::Quaterniond(Eigen::Map<const Eigen::Quaterniond>(parameters[i])), J_r[i], jacobians[i]);
    }
    if (jacobians[n + i]) SetJacobian<2, 3>(J_p[i], jacobians[n + i]);
  }
  const Mat23 W_pi = w_ * J_pi;
  if (jacobians[2 * n]) {
    const Mat23 J = W_pi * (-R_ic.transpose() * b.R.transpose() * a.R * R_ic * so3::Hat(x_ca) + so3::Hat(x_cb));
    SetQuatJacobian<2>(Eigen::Quaterniond(q_ic), J, jacobians[2 * n]);
  }
  if (jacobians[2 * n + 1]) {
    SetJacobian<2, 3>((W_pi * R_ic.transpose() * (b.R.transpose() * a.R - Eigen::Matrix3d::Identity())).eval(),
                      jacobians[2 * n + 1]);
  }
  if (jacobians[2 * n + 2]) {
    const Eigen::Vector2d J = B * (-a.R * R_ic * f_a_ / (rho * rho));  // Eq. (46)
    SetJacobian<2, 1>(J, jacobians[2 * n + 2]);
  }
  if (rates) {
    // Eq. (47): both frames move along the spline when t_C changes.
    const Eigen::Vector3d dx_g = a.R * so3::Hat(a.w) * q + a.v;
    const Eigen::Vector3d dy_b = -so3::Hat(b.w) * y_b + b.R.transpose() * (dx_g - b.v);
    SetJacobian<2, 1>((A * dy_b).eval(), jacobians[2 * n + 3]);
  }
  return true;
}

HeldFramesReprojectionFactor::HeldFramesReprojectionFactor(const Eigen::Isometry3d& T_cb_ca,
                                                           const Eigen::Vector3d& bearing_a, const Eigen::Vector2d& uv_b,
                                                           std::shared_ptr<const visual::CameraModel> camera,
                                                           double sigma_px)
    : R_ba_(T_cb_ca.linear()),
      t_ba_(T_cb_ca.translation()),
      f_a_(bearing_a.normalized()),
      z_b_(uv_b),
      camera_(std::move(camera)),
      w_(1.0 / sigma_px) {}

bool HeldFramesReprojectionFactor::Evaluate(double const* const* parameters, double* residuals,
                                            double** jacobians) const {
  const double rho = parameters[0][0];
  const Eigen::Vector3d x_cb = R_ba_ * (f_a_ / rho) + t_ba_;
  Eigen::Vector2d uv;
  Mat23 J_pi;
  const bool jac = jacobians && jacobians[0];
  if (!camera_->Project(x_cb, &uv, jac ? &J_pi : nullptr)) return false;
  Eigen::Map<Eigen::Vector2d> r(residuals);
  r = w_ * (uv - z_b_);
  if (jac) {
    Eigen::Map<Eigen::Vector2d> J(jacobians[0]);
    J = -w_ * J_pi * R_ba_ * f_a_ / (rho * rho);
  }
  return true;
}

HeldAnchorReprojectionFactor::HeldAnchorReprojectionFactor(const Eigen::Isometry3d& T_w_ca, const SplineTime& target,
                                                           double dt_ns, const Eigen::Isometry3d& T_i_c,
                                                           const Eigen::Vector3d& bearing_a, const Eigen::Vector2d& uv_b,
                                                           std::shared_ptr<const visual::CameraModel> camera,
                                                           double sigma_px)
    : R_w_ca_(T_w_ca.linear()),
      R_ic_(T_i_c.linear()),
      p_w_ca_(T_w_ca.translation()),
      t_ic_(T_i_c.translation()),
      f_a_(bearing_a.normalized()),
      target_(target),
      dt_ns_(dt_ns),
      z_b_(uv_b),
      camera_(std::move(camera)),
      w_(1.0 / sigma_px) {
  set_num_residuals(2);
  for (int k = 0; k < kOrder; ++k) mutable_parameter_block_sizes()->push_back(4);
  for (int k = 0; k < kOrder; ++k) mutable_parameter_block_sizes()->push_back(3);
  mutable_parameter_block_sizes()->push_back(1);  // rho
  mutable_parameter_block_sizes()->push_back(1);  // t_C
}

bool HeldAnchorReprojectionFactor::Evaluate(double const* const* parameters, double* residuals,
                                            double** jacobians) const {
  const double rho = parameters[2 * kOrder][0];
  const double t_c = parameters[2 * kOrder + 1][0];
  bool knot_jac = false;
  for (int i = 0; jacobians && i < 2 * kOrder; ++i) knot_jac = knot_jac || jacobians[i] != nullptr;
  const bool rates = jacobians && jacobians[2 * kOrder + 1];
  const KnotUnion knots({target_.segment});
  const FrameState b =
      EvalFrame(parameters, knots, target_.segment, target_.U(t_c, dt_ns_), 1e9 / dt_ns_, knot_jac, rates);
  const Eigen::Vector3d x_g = R_w_ca_ * (f_a_ / rho) + p_w_ca_;
  const Eigen::Vector3d y_b = b.R.transpose() * (x_g - b.p);
  const Eigen::Vector3d x_cb = R_ic_.transpose() * (y_b - t_ic_);
  Eigen::Vector2d uv;
  Mat23 J_pi;
  if (!camera_->Project(x_cb, &uv, jacobians ? &J_pi : nullptr)) return false;
  Eigen::Map<Eigen::Vector2d> r(residuals);
  r = w_ * (uv - z_b_);
  if (!jacobians) return true;
  const Mat23 A = w_ * J_pi * R_ic_.transpose();  // d r / d y_b
  const Mat23 B = A * b.R.transpose();             // d r / d x_G
  if (knot_jac) {
    const Mat23 d_eps = A * so3::Hat(y_b);
    for (int m = 0; m < kOrder; ++m) {
      if (jacobians[m]) {
        SetQuatJacobian<2>(Eigen::Quaterniond(Eigen::Map<const Eigen::Quaterniond>(parameters[m])),
                           (d_eps * b.J_rot.d_knot[m]).eval(), jacobians[m]);
      }
      if (jacobians[kOrder + m]) SetJacobian<2, 3>((-B * b.J_pos.weight[m]).eval(), jacobians[kOrder + m]);
    }
  }
  if (jacobians[2 * kOrder]) {
    const Eigen::Vector2d J = B * (-R_w_ca_ * f_a_ / (rho * rho));
    SetJacobian<2, 1>(J, jacobians[2 * kOrder]);
  }
  if (rates) {
    const Eigen::Vector3d dy_b = -so3::Hat(b.w) * y_b - b.R.transpose() * b.v;
    SetJacobian<2, 1>((A * dy_b).eval(), jacobians[2 * kOrder + 1]);
  }
  return true;
}

}  // namespace clic::factor
