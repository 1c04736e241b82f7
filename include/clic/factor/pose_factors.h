#pragma once
/// Factors on spline poses and velocities, and the pose-graph edge between two discrete poses.
///
/// VelocityFactor (paper Eq. 25, initialization of new control points):
///   r = W (v_hat - v(t)),  dr/dp_m = -W lambda'_m I.   Blocks: 4 position knots.
///
/// AbsolutePoseFactor (anchoring): r = sqrt_info [Log(R_m^T R(t)); p(t) - p_m],
///   dr_R/d eps = Jr^-1(r_R).   Blocks: 4 rotation knots, 4 position knots.
///
/// RelativePoseFactor (loop closure, pose-graph edges on the spline) between times a and b:
///   r = sqrt_info [Log(dR_m^T R_a^T R_b); R_a^T (p_b - p_a) - dp_m]
///   dr_R/d eps_b = Jr^-1(r_R),  dr_R/d eps_a = -Jr^-1(r_R) R_b^T R_a,
///   dr_p/d eps_a = [R_a^T (p_b - p_a)]x,  dr_p/dp_b = R_a^T = -dr_p/dp_a.
///   Blocks: the union of the two times' rotation knots, then of their position knots.
///
/// AngularVelocityFactor (loop correction, keeps the gyro shape of the spline):
///   r = W (w(t) - w_m),  w = R^T dR/dt the body rate,  dr/d delta_m = W dw/d delta_m.
///   Blocks: 4 rotation knots.
///
/// BodyVelocityFactor (loop correction, keeps the body-frame velocity: a rigid correction rotates
/// the world-frame velocity but leaves R^T v unchanged):
///   r = W (R^T(t) v(t) - v_m),
///   dr/d eps = W [R^T v]x  (R <- R Exp(eps): Exp(-eps) R^T v ~= R^T v + [R^T v]x eps), times
///   d eps/d delta_m of the spline's rotation,  dr/dp_m = W lambda'_m R^T.
///   Blocks: 4 rotation knots, 4 position knots.
///
/// PoseGraphEdgeFactor (loop closure, stage 1: an edge i -> j between two discrete poses):
///   r = sqrt_info [Log(dR_m^T R_i^T R_j); R_i^T (p_j - p_i) - dp_m]
///   dr_R/d eps_j = Jr^-1(r_R),  dr_R/d eps_i = -Jr^-1(r_R) R_j^T R_i,
///   dr_p/d eps_i = [R_i^T (p_j - p_i)]x,  dr_p/dp_j = R_i^T = -dr_p/dp_i
///   (the residual of RelativePoseFactor, on the poses themselves instead of spline times).
///   Blocks: q_i (4), p_i (3), q_j (4), p_j (3).
#include <ceres/cost_function.h>
#include <ceres/sized_cost_function.h>

#include "clic/factor/factor_common.h"

namespace clic::factor {

class VelocityFactor final : public ceres::SizedCostFunction<3, 3, 3, 3, 3> {
 public:
  VelocityFactor(const Eigen::Vector3d& v_w, double u, double inv_dt, double sigma);
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;
  /// Its parameter blocks: the position knots of the segment.
  template <typename Spline>
  static std::vector<double*> Blocks(Spline& spline, int64_t segment) {
    return PositionBlocks(spline, segment);
  }

 private:
  Eigen::Vector3d v_;
  double u_, inv_dt_, w_;
};

using Matrix6d = Eigen::Matrix<double, 6, 6>;

class AbsolutePoseFactor final : public ceres::SizedCostFunction<6, 4, 4, 4, 4, 3, 3, 3, 3> {
 public:
  AbsolutePoseFactor(const Eigen::Quaterniond& q_w_b, const Eigen::Vector3d& p_w_b, double u, double inv_dt,
                     const Matrix6d& sqrt_info);
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;
  /// Its parameter blocks: the knots of the segment.
  template <typename Spline>
  static std::vector<double*> Blocks(Spline& spline, int64_t segment) {
    return SegmentBlocks(spline, segment);
  }

 private:
  Eigen::Quaterniond q_;
  Eigen::Vector3d p_;
  double u_, inv_dt_;
  Matrix6d sqrt_info_;
};

class RelativePoseFactor final : public ceres::CostFunction {
 public:
  /// The measured T_a_b = (dq, dp) between spline times a and b (segments and u of each).
  RelativePoseFactor(int64_t segment_a, double u_a, int64_t segment_b, double u_b, double inv_dt,
                     const Eigen::Quaterniond& dq_a_b, const Eigen::Vector3d& dp_a_b, const Matrix6d& sqrt_info);
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;
  /// The global knot indices of the rotation blocks (and, in the same order, of the position blocks).
  const std::vector<int64_t>& Knots() const { return knots_.Knots(); }
  /// Its parameter blocks: the rotation knots of Knots(), then their position knots.
  template <typename Spline>
  std::vector<double*> Blocks(Spline& spline) const {
    return KnotListBlocks(spline, Knots());
  }

 private:
  KnotUnion knots_;
  int64_t seg_[2];
  double u_[2];
  double inv_dt_;
  Eigen::Quaterniond dq_;
  Eigen::Vector3d dp_;
  Matrix6d sqrt_info_;
};

/// The body rate w_m at a spline time (segment's u) to keep, with an isotropic sigma (rad/s).
class AngularVelocityFactor final : public ceres::SizedCostFunction<3, 4, 4, 4, 4> {
 public:
  AngularVelocityFactor(const Eigen::Vector3d& w_b, double u, double inv_dt, double sigma);
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;
  /// Its parameter blocks: the rotation knots of the segment.
  template <typename Spline>
  static std::vector<double*> Blocks(Spline& spline, int64_t segment) {
    return RotationBlocks(spline, segment);
  }

 private:
  Eigen::Vector3d w_;
  double u_, inv_dt_, weight_;
};

/// The body-frame velocity v_m = R^T v at a spline time to keep, with an isotropic sigma (m/s).
class BodyVelocityFactor final : public ceres::SizedCostFunction<3, 4, 4, 4, 4, 3, 3, 3, 3> {
 public:
  BodyVelocityFactor(const Eigen::Vector3d& v_b, double u, double inv_dt, double sigma);
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;
  /// Its parameter blocks: the knots of the segment.
  template <typename Spline>
  static std::vector<double*> Blocks(Spline& spline, int64_t segment) {
    return SegmentBlocks(spline, segment);
  }

 private:
  Eigen::Vector3d v_;
  double u_, inv_dt_, weight_;
};

/// The measured T_i_j = (dq, dp) between two poses of a pose graph.
class PoseGraphEdgeFactor final : public ceres::SizedCostFunction<6, 4, 3, 4, 3> {
 public:
  PoseGraphEdgeFactor(const Eigen::Quaterniond& dq_i_j, const Eigen::Vector3d& dp_i_j, const Matrix6d& sqrt_info);
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;
  static std::vector<double*> Blocks(double* q_i, double* p_i, double* q_j, double* p_j) { return {q_i, p_i, q_j, p_j}; }

 private:
  Eigen::Quaterniond dq_;
  Eigen::Vector3d dp_;
  Matrix6d sqrt_info_;
};

}  // namespace clic::factor
