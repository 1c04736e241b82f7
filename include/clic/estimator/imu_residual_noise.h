#pragma once
/// The noise of the IMU factors as the residuals show it (imu.adaptive_noise).
///
/// An IMU sample compares the spline's rate and specific force with the sensor's. The sensor's
/// white noise (imu.gyro_noise, imu.accel_noise) is only part of the difference: the rest is the
/// motion a cubic spline of the knot spacing cannot follow (a hand's jitter, footsteps, a frame's
/// vibration above a few Hz; on hand-held sequences 10-40 times the white noise of the paper's
/// configs). Weighted by the white noise alone, the IMU factors outweigh the LiDAR and the camera
/// by that much and the smoother bends the spline and t_I to fit what it cannot represent.
///
/// This tracks the mean square of the IMU residuals per sensor (gyro, accelerometer) after each
/// window's solve, averaged over about memory_s of windows, and gives the next window's factors
/// sigma = max(white, sqrt(that mean square)), at most max_scale times the white noise.
#include <Eigen/Core>

#include <vector>

#include "clic/factor/imu_factor.h"

namespace clic::estimator {

class ImuResidualNoise {
 public:
  /// enabled false: Current() is the white noise, always.
  ImuResidualNoise(const factor::ImuNoise& white, bool enabled, double memory_s, double max_scale);

  /// The per-sample sigmas for the next window's IMU factors.
  const factor::ImuNoise& Current() const { return current_; }
  /// After a window of window_s seconds: the residuals (in rad/s and m/s^2, not whitened) of its
  /// IMU samples at the solved state. A window without samples changes nothing.
  void Update(const std::vector<Eigen::Vector3d>& gyro_residuals, const std::vector<Eigen::Vector3d>& accel_residuals,
              double window_s);
  /// The current sigmas over the white ones (>= 1).
  double GyroScale() const { return current_.gyro_sigma / white_.gyro_sigma; }
  double AccelScale() const { return current_.accel_sigma / white_.accel_sigma; }

 private:
  factor::ImuNoise white_, current_;
  bool enabled_;
  double memory_s_, max_scale_;
  double gyro_ms_, accel_ms_;  ///< averaged mean squares per axis
};

}  // namespace clic::estimator
