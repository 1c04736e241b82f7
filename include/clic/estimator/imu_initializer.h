#pragma once
/// Static initialization from the first IMU samples (paper Sec. V-C1): while the sensor stands
/// still, the mean specific force gives the gravity direction (the world z axis) and the mean
/// rate the gyro bias. A start that is not static is reported once and retried on later samples.
#include <Eigen/Geometry>
#include <deque>
#include <optional>

#include "clic/common/log.h"
#include "clic/common/types.h"

namespace clic::estimator {

struct InitializerOptions {
  /// Length of the static window averaged (s).
  double window_s = 0.5;
  /// Static if every axis' standard deviation stays below these (rad/s, m/s^2): a few times the
  /// discrete IMU noise of common sensors, far below any hand-held or vehicle motion.
  double max_gyro_std = 0.05;
  double max_accel_std = 0.3;
  /// ... and the mean rate (the gyro bias it would be) below this on every axis (rad/s): a smooth,
  /// steady turn has a small standard deviation too (a drone yawing at 0.07-0.13 rad/s passed the
  /// test without it). Well above the zero-rate offset of the common MEMS gyros (~0.02 rad/s).
  double max_gyro_mean = 0.05;
  /// The mean specific force must be within this of the gravity magnitude (m/s^2).
  double max_gravity_error = 0.5;
  /// After the initialization the sensor is held still (zero-velocity factors) until a window's
  /// mean gyro or specific force leaves the static period's by more than motion_sigmas standard
  /// errors on any axis (the first motion; never again after it). 0: not held.
  double motion_sigmas = 4.0;
  double gravity = 9.81;
};

struct InitialState {
  int64_t t_ns = 0;  ///< end of the static window
  Eigen::Quaterniond q_w_i = Eigen::Quaterniond::Identity();  ///< yaw 0, z along -gravity
  Eigen::Vector3d gyro_bias = Eigen::Vector3d::Zero();
  Eigen::Vector3d gyro_std = Eigen::Vector3d::Zero();
  Eigen::Vector3d accel_std = Eigen::Vector3d::Zero();
  Eigen::Vector3d accel_mean = Eigen::Vector3d::Zero();  ///< mean specific force (body frame)
  int samples = 0;  ///< in the static window: the gyro bias is known to gyro_std / sqrt(samples)
  /// The part of the accelerometer bias a static period shows: along the mean specific force, its
  /// magnitude less the gravity, (|f| - g) f/|f|. Across gravity it is zero (it looks like a tilt).
  Eigen::Vector3d accel_bias = Eigen::Vector3d::Zero();
  /// A re-initialization after a divergence (Estimator::Seed) starts from a state in motion: the
  /// last healthy one, propagated with the IMU. Static initialization: zero, zero, false.
  Eigen::Vector3d p_w_i = Eigen::Vector3d::Zero();
  Eigen::Vector3d v_w = Eigen::Vector3d::Zero();
  Eigen::Vector2d gravity_tilt = Eigen::Vector2d::Zero();
  bool seeded = false;
};

class ImuInitializer {
 public:
  ImuInitializer(const InitializerOptions& options, Logger logger);
  /// Adds a sample; returns the initial state once a static window has been seen.
  std::optional<InitialState> Add(const ImuSample& s);

 private:
  InitializerOptions o_;
  Logger log_;
  std::deque<ImuSample> window_;
  int rejections_ = 0;
};

}  // namespace clic::estimator
