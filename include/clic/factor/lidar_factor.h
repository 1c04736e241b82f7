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
#include <ceres/sized_cost_function.h>

#include "clic/factor/factor_common.h"

namespace clic::factor {

class LidarPlaneFactor final : public ceres::SizedCostFunction<1, 4, 4, 4, 4, 3, 3, 3, 3, 4, 3> {
 public:
  /// u: the point's position in its segment; inv_dt: 1 / knot spacing (1/s); sigma: point noise (m).
  LidarPlaneFactor(const Eigen::Vector3d& p_l, const Eigen::Vector3d& normal_w, double d_w, double u, double inv_dt,
                   double sigma);
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

 private:
  Eigen::Vector3d p_l_, n_;
  double d_, u_, inv_dt_, w_;
};

}  // namespace clic::factor
