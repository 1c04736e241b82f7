#pragma once
/// Raw IMU factor (paper Eq. 15-18, Appendix Eq. 29-35) and bias random-walk factor (Eq. 19,
/// 36-37).
///
/// IMU, at the corrected time tau = t_m + t_I:
///   r_w = W_g (w(tau) + b_g - w_m),    r_a = W_a (R^T(tau) (a(tau) - g) + b_a - a_m)
/// with body rate w and world acceleration a of the spline, gravity g in the world frame, W =
/// 1 / sigma_discrete. The world frame is the one of the initialization (z up), which a static
/// period aligns with gravity only up to the accelerometer bias across it; so gravity is
/// g = Exp([theta_x theta_y 0]) g_0 with g_0 = [0 0 -9.81] and a tilt theta estimated with the
/// trajectory (held at zero when it is not estimated, the paper's fixed gravity).
/// Jacobians (right perturbation of R(tau), Eq. 30-35):
///   dr_w/d eps = W_g dw/d eps,   dr_a/d eps = W_a [R^T (a - g)]x,   dr_a/dp knots = W_a R^T da/dp,
///   dr/db = W,   dr_w/dt_I = W_g dw/dt,   dr_a/dt_I = W_a (-[w]x R^T (a - g) + R^T da/dt)   (Eq. 33),
///   dr_a/d theta = -W_a R^T dg/d theta,   dg/d phi = -Exp(phi) [g_0]x Jr(phi)  (its first two columns).
///
/// Parameter blocks: 4 rotation knots, 4 position knots, b_g (3), b_a (3), t_I (1, seconds),
/// theta (2, rad).
#include <ceres/sized_cost_function.h>

#include "clic/factor/factor_common.h"

namespace clic::factor {

/// Gravity in the world frame for the tilt theta: Exp([theta_x theta_y 0]) g_0; with d_theta, its
/// 3x2 Jacobian.
Eigen::Vector3d TiltedGravity(const Eigen::Vector3d& g0, const double* theta,
                              Eigen::Matrix<double, 3, 2>* d_theta = nullptr);

struct ImuNoise {
  double gyro_sigma = 1e-2;   ///< discrete white noise of one gyro sample (rad/s)
  double accel_sigma = 1e-1;  ///< discrete white noise of one accel sample (m/s^2)
  /// From continuous densities (rad/s/sqrt(Hz), m/s^2/sqrt(Hz)) at the IMU rate (Hz).
  static ImuNoise FromDensities(double gyro_density, double accel_density, double rate_hz);
};

class ImuFactor final : public ceres::SizedCostFunction<6, 4, 4, 4, 4, 3, 3, 3, 3, 3, 3, 1, 2> {
 public:
  /// time: the sample's stamp on the knot grid (before the offset); dt_ns: knot spacing;
  /// gravity_w: g_0, the gravity at zero tilt.
  ImuFactor(const SplineTime& time, double dt_ns, const Eigen::Vector3d& gyro, const Eigen::Vector3d& accel,
            const Eigen::Vector3d& gravity_w, const ImuNoise& noise);
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;
  /// Its blocks after the segment's 2 kOrder knots: b_g, b_a, t_I, theta.
  static constexpr int kGyroBiasBlock = 2 * kOrder, kAccelBiasBlock = kGyroBiasBlock + 1,
                       kTimeOffsetBlock = kGyroBiasBlock + 2, kTiltBlock = kGyroBiasBlock + 3, kNumBlocks = kTiltBlock + 1;
  /// Its parameter blocks: the knots of `segment` (the time's), b_g, b_a, t_I, theta.
  template <typename Spline>
  static std::vector<double*> Blocks(Spline& spline, int64_t segment, double* b_g, double* b_a, double* t_i,
                                     double* tilt) {
    return Append(SegmentBlocks(spline, segment), {b_g, b_a, t_i, tilt});
  }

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
  static std::vector<double*> Blocks(double* b_g_prev, double* b_a_prev, double* b_g, double* b_a) {
    return {b_g_prev, b_a_prev, b_g, b_a};
  }

 private:
  double w_g_, w_a_;
};

}  // namespace clic::factor
