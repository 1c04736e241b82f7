#pragma once
/// Static initialization from the first IMU samples (paper Sec. V-C1): while the sensor stands
/// still, the mean specific force gives the gravity direction (the world z axis) and the mean
/// rate the gyro bias. A start that is not static is reported once and retried on later samples.
#include <Eigen/Geometry>
#include <deque>
#include <optional>
#include <string>

#include "clic/common/log.h"
#include "clic/common/types.h"
#include "clic/common/option_table.h"

namespace clic::estimator {

/// Config section init. max_gyro_std, max_accel_std: a few times the discrete IMU noise of
/// common sensors, far below any hand-held or vehicle motion. max_gyro_mean: a smooth, steady turn
/// has a small standard deviation too (a drone yawing at 0.07-0.13 rad/s passed without it); well
/// above the zero-rate offset of the common MEMS gyros (~0.02 rad/s). block_s: the deviations are
/// those of the means of blocks this long, so that a platform's vibration (a drone's motors at
/// 100-250 Hz, an engine at 20-80 Hz: 1 m/s^2 RMS and more on the raw samples) averages out while
/// a motion, slower than that, does not.
#define CLIC_INITIALIZER_OPTIONS(X)                                                                    \
  X(opt, double, window_s, 0.5, "s", x > 0, "length of the static window averaged")                   \
  X(opt, double, block_s, 0.05, "s", x >= 0, "the static test looks at the means of blocks this long (0: at the samples) ...") \
  X(opt, double, max_gyro_std, 0.05, "rad/s", x > 0, "... static if on every gyro axis their standard deviation stays below this ...") \
  X(opt, double, max_accel_std, 0.3, "m/s^2", x > 0, "... and on every accelerometer axis below this ...") \
  X(opt, double, max_gyro_mean, 0.05, "rad/s", x > 0, "... and the mean rate (the gyro bias it would be) below this on every axis") \
  X(opt, double, max_gravity_error, 0.5, "m/s^2", x > 0, "the mean specific force must be within this of the gravity magnitude") \
  X(opt, double, motion_sigmas, 4.0, "sigmas", x >= 0, "held still (zero velocity) until a window's mean gyro or specific force leaves the static period's by this many standard errors (0: not held)")

struct InitializerOptions {
  CLIC_INITIALIZER_OPTIONS(CLIC_OPTION_MEMBER)
  CLIC_OPTION_VISITOR(CLIC_INITIALIZER_OPTIONS)
  double gravity = 9.81;  ///< imu.gravity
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
  /// Why no initial state has come yet, for a run that ends without one: no sample, too short a
  /// span of samples, or never static (with the last window's statistics against the limits).
  std::string Status() const;

 private:
  InitializerOptions o_;
  Logger log_;
  std::deque<ImuSample> window_;
  int rejections_ = 0;
  int64_t samples_ = 0;
  int64_t first_ns_ = 0, last_ns_ = 0;
  std::string last_rejection_;  ///< the statistics of the last window found not static
};

}  // namespace clic::estimator
