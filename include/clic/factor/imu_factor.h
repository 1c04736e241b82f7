#pragma once
/// Raw IMU factor (paper Eq. 15-18, Appendix Eq. 29-35) and bias random-walk factor (Eq. 19,
/// 36-37).
///
/// IMU, at the corrected time tau = t_m + t_I:
///   r_w = W_g (w(tau) + b_g - w_m),    r_a = W_a (R^T(tau) (a(tau) - g) + b_a - a_m)
/// with body rate w and world acceleration a of the spline, gravity g in the world frame (the
/// world frame of this project has z up, g = [0 0 -9.81]), W = 1 / sigma_discrete.
/// Jacobians (right perturbation of R(tau), Eq. 30-35):
///   dr_w/d eps = W_g dw/d eps,   dr_a/d eps = W_a [R^T (a - g)]x,   dr_a/dp knots = W_a R^T da/dp,
///   dr/db = W,   dr_w/dt_I = W_g dw/dt,   dr_a/dt_I = W_a (-[w]x R^T (a - g) + R^T da/dt)   (Eq. 33).
///
/// Parameter blocks: 4 rotation knots, 4 position knots, b_g (3), b_a (3), t_I (1, seconds).
#include <ceres/sized_cost_function.h>

#include "clic/factor/factor_common.h"

namespace clic::factor {

struct ImuNoise {
  double gyro_sigma = 1e-2;   ///< discrete white noise of one gyro sample (rad/s)
  double accel_sigma = 1e-1;  ///< discrete white noise of one accel sample (m/s^2)
  /// From continuous densities (rad/s/sqrt(Hz), m/s^2/sqrt(Hz)) at the IMU rate (Hz).
  static ImuNoise FromDensities(double gyro_density, double accel_density, double rate_hz);
};

class ImuFactor final : public ceres::SizedCostFunction<6, 4, 4, 4, 4, 3, 3, 3, 3, 3, 3, 1> {
 public:
  /// time: the sample's stamp on the knot grid (before the offset); dt_ns: knot spacing.
  ImuFactor(const SplineTime& time, double dt_ns, const Eigen::Vector3d& gyro, const Eigen::Vector3d& accel,
            const Eigen::Vector3d& gravity_w, const ImuNoise& noise);
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

 private:
  SplineTime time_;
  double dt_ns_;
  Eigen::Vector3d gyro_, accel_, gravity_;
  double w_g_, w_a_;
};

/// Bias random walk between consecutive windows:
///   r = [W_bg (b_g^k - b_g^{k-1}); W_ba (b_a^k - b_a^{k-1})],  W = 1 / (walk_density sqrt(dt)).
/// Parameter blocks: b_g^{k-1}, b_a^{k-1}, b_g^k, b_a^k (3 each).
class BiasRandomWalkFactor final : public ceres::SizedCostFunction<6, 3, 3, 3, 3> {
 public:
  /// gyro_walk, accel_walk: continuous random-walk densities; dt_s: time between the two biases.
  BiasRandomWalkFactor(double gyro_walk, double accel_walk, double dt_s);
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

 private:
  double w_g_, w_a_;
};

}  // namespace clic::factor
