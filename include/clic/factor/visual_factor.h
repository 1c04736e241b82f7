#pragma once
/// Visual reprojection factor (paper Eq. 20-21, Appendix Eq. 42-51), with the landmark as the
/// inverse distance rho along the unit bearing f_a of its observation in the anchor frame (so
/// fisheye rays beyond 90 degrees work too), and the residual in pixels through the camera model:
///
///   T_G_Ca = T_G_I(tau_a) T_I_C,   x_G = R_G_Ca f_a / rho + p_G_Ca,
///   x_Cb = R_I_C^T (R(tau_b)^T (x_G - p(tau_b)) - t_I_C),   r = W (pi(x_Cb) - z_b),
///   tau = t + t_C for both frames (camera time offset).
/// Jacobians (right perturbations; y_b = R_b^T (x_G - p_b), q = R_I_C f_a / rho + t_I_C):
///   dx_Cb/d eps_b = R_IC^T [y_b]x,          dx_Cb/dp_b = -R_IC^T R_b^T,
///   dx_G /d eps_a = -R_a [q]x,              dx_G /dp_a = I,     dx_G/d rho = -R_G_Ca f_a / rho^2,
///   dx_Cb/d eps_IC = -R_IC^T R_b^T R_a R_IC [f_a / rho]x + [x_Cb]x,
///   dx_Cb/dt_IC = R_IC^T (R_b^T R_a - I),
///   dx_Cb/dt_C = R_IC^T R_b^T (R_a [w_a]x q + v_a) - R_IC^T ([w_b]x y_b + R_b^T v_b)   (Eq. 47).
///
/// Parameter blocks: the union of both frames' rotation knots, then of their position knots,
/// q_I_C (4), t_I_C (3), rho (1), t_C (1, seconds).
#include <ceres/cost_function.h>
#include <ceres/sized_cost_function.h>

#include <Eigen/Geometry>

#include <memory>

#include "clic/factor/factor_common.h"
#include "clic/visual/camera_model.h"

namespace clic::factor {

class ReprojectionFactor final : public ceres::CostFunction {
 public:
  /// anchor/target: the frames' stamps on the knot grid (before t_C); bearing_a: unit bearing of
  /// the anchor observation; uv_b: the observation in the target frame (px); sigma in px.
  ReprojectionFactor(const SplineTime& anchor, const SplineTime& target, double dt_ns,
                     const Eigen::Vector3d& bearing_a, const Eigen::Vector2d& uv_b,
                     std::shared_ptr<const visual::CameraModel> camera, double sigma_px);
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;
  const std::vector<int64_t>& Knots() const { return knots_.Knots(); }
  /// Its parameter blocks: the rotation knots of Knots(), their position knots, q_IC, t_IC, rho, t_C.
  template <typename Spline>
  std::vector<double*> Blocks(Spline& spline, double* q_ic, double* t_ic, double* rho, double* t_c) const {
    return Append(KnotListBlocks(spline, Knots()), {q_ic, t_ic, rho, t_c});
  }

 private:
  SplineTime time_[2];
  double dt_ns_;
  KnotUnion knots_;
  Eigen::Vector3d f_a_;
  Eigen::Vector2d z_b_;
  std::shared_ptr<const visual::CameraModel> camera_;
  double w_;
};

/// The same residual when both frames' poses, the extrinsic and t_C are held (the common case of
/// an observation in an older keyframe): with T_Cb_Ca = (T_G_Cb)^-1 T_G_Ca fixed,
///   r = W (pi(R_ba f_a / rho + t_ba) - z_b),   dr/drho = -W J_pi R_ba f_a / rho^2,
/// one parameter block (rho) instead of the knots', and no spline evaluation. It agrees with
/// ReprojectionFactor at the poses it was built from.
class HeldFramesReprojectionFactor final : public ceres::SizedCostFunction<2, 1> {
 public:
  HeldFramesReprojectionFactor(const Eigen::Isometry3d& T_cb_ca, const Eigen::Vector3d& bearing_a,
                               const Eigen::Vector2d& uv_b, std::shared_ptr<const visual::CameraModel> camera,
                               double sigma_px);
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;
  static std::vector<double*> Blocks(double* rho) { return {rho}; }

 private:
  Eigen::Matrix3d R_ba_;
  Eigen::Vector3d t_ba_, f_a_;
  Eigen::Vector2d z_b_;
  std::shared_ptr<const visual::CameraModel> camera_;
  double w_;
};

/// The same residual when the anchor frame's pose and the extrinsic are held and only the target
/// frame is on active control points (an older keyframe seen again by a new frame): with
/// x_G = T_G_Ca f_a / rho fixed up to rho, the blocks are the target's 4 rotation knots, its 4
/// position knots, rho and t_C, and only the target's pose is evaluated on the spline. t_C moves
/// the target along the spline (the second half of Eq. 47):
///   dx_Cb/dt_C = -R_IC^T ([w_b]x y_b + R_b^T v_b);
/// the anchor's pose stays where it was held (its frame is before the window).
class HeldAnchorReprojectionFactor final : public ceres::CostFunction {
 public:
  HeldAnchorReprojectionFactor(const Eigen::Isometry3d& T_w_ca, const SplineTime& target, double dt_ns,
                               const Eigen::Isometry3d& T_i_c, const Eigen::Vector3d& bearing_a,
                               const Eigen::Vector2d& uv_b, std::shared_ptr<const visual::CameraModel> camera,
                               double sigma_px);
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;
  /// The target's knots (first_knot .. first_knot + 3): the first 8 blocks, rotations then positions.
  int64_t FirstKnot() const { return target_.segment; }
  /// Its parameter blocks: the target segment's knots, rho, t_C.
  template <typename Spline>
  std::vector<double*> Blocks(Spline& spline, double* rho, double* t_c) const {
    return Append(SegmentBlocks(spline, target_.segment), {rho, t_c});
  }

 private:
  Eigen::Matrix3d R_w_ca_, R_ic_;
  Eigen::Vector3d p_w_ca_, t_ic_, f_a_;
  SplineTime target_;
  double dt_ns_;
  Eigen::Vector2d z_b_;
  std::shared_ptr<const visual::CameraModel> camera_;
  double w_;
};

/// A prior on a landmark's inverse distance (the depth the LiDAR map gives along its anchor ray):
///   r = (rho - rho_0) / sigma,   dr/drho = 1 / sigma.   One block: rho.
class InverseDistancePriorFactor final : public ceres::SizedCostFunction<1, 1> {
 public:
  InverseDistancePriorFactor(double rho_0, double sigma) : rho_0_(rho_0), w_(1.0 / sigma) {}
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    residuals[0] = w_ * (parameters[0][0] - rho_0_);
    if (jacobians && jacobians[0]) jacobians[0][0] = w_;
    return true;
  }
  static std::vector<double*> Blocks(double* rho) { return {rho}; }

 private:
  double rho_0_, w_;
};

}  // namespace clic::factor
