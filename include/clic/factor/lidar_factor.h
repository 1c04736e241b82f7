#pragma once
/// LiDAR point-to-plane factor (paper Eq. 13-14, Appendix Eq. 38-41).
///
///   p_I = R_IL p_L + t_IL,   p_G = R(t) p_I + p(t),   r = w (n^T p_G + d)
/// with the IMU trajectory (R, p) of the spline segment that holds the point's time, the
/// LiDAR-IMU extrinsic (R_IL, t_IL), a map plane n^T x + d = 0 (unit n) and w = 1 / sigma.
/// Jacobians (right perturbations):
///   dr/d eps_R(t) = -w n^T R [p_I]x,   dr/dp(t) = w n^T,
///   dr/d eps_IL   = -w n^T R R_IL [p_L]x,   dr/dt_IL = w n^T R,
/// chained to the knots through the spline's Jacobians.
///
/// Parameter blocks: 4 rotation knots (4 each), 4 position knots (3 each), q_IL (4), t_IL (3).
#include <ceres/cost_function.h>
#include <ceres/loss_function.h>
#include <ceres/sized_cost_function.h>

#include <memory>
#include <vector>

#include "clic/factor/factor_common.h"
#include "clic/factor/loss.h"

namespace clic::factor {

class LidarPlaneFactor final : public ceres::SizedCostFunction<1, 4, 4, 4, 4, 3, 3, 3, 3, 4, 3> {
 public:
  /// u: the point's position in its segment; inv_dt: 1 / knot spacing (1/s); sigma: point noise (m).
  LidarPlaneFactor(const Eigen::Vector3d& p_l, const Eigen::Vector3d& normal_w, double d_w, double u, double inv_dt,
                   double sigma);
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;
  /// Its parameter blocks: the knots of the point's segment, q_IL, t_IL.
  template <typename Spline>
  static std::vector<double*> Blocks(Spline& spline, int64_t segment, double* q_il, double* t_il) {
    return Append(SegmentBlocks(spline, segment), {q_il, t_il});
  }

 private:
  Eigen::Vector3d p_l_, n_;
  double d_, u_, inv_dt_, w_;
};

/// Every point of one LiDAR in one spline segment as one residual block (the same residuals and
/// blocks as LidarPlaneFactor, one row per point): the segment's knot differences and Jr^-1 are
/// computed once per evaluation instead of once per point, and Ceres handles one block instead
/// of hundreds. The robust loss, which Ceres applies per block, is folded into each row:
///   r'_i = sign(r_i) sqrt(rho(r_i^2)),   dr'_i/dx = rho'(r_i^2) r_i / r'_i  dr_i/dx,
/// so that sum r'_i^2 = sum rho(r_i^2) is exactly the robust cost.
class LidarSegmentFactor final : public ceres::CostFunction {
 public:
  struct Point {
    Eigen::Vector3d p_l;
    Eigen::Vector3d normal_w;
    double d_w;
    double u;
  };
  LidarSegmentFactor(std::vector<Point> points, double inv_dt, double sigma, const LossOptions& loss);
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;
  size_t NumPoints() const { return points_.size(); }
  /// Its parameter blocks: those of LidarPlaneFactor.
  template <typename Spline>
  static std::vector<double*> Blocks(Spline& spline, int64_t segment, double* q_il, double* t_il) {
    return LidarPlaneFactor::Blocks(spline, segment, q_il, t_il);
  }

 private:
  std::vector<Point> points_;
  double inv_dt_, w_;
  std::unique_ptr<ceres::LossFunction> loss_;
};

}  // namespace clic::factor
