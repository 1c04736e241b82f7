#pragma once
/// Reads EstimatorOptions from a Config (the keys of config/<dataset>/<setup>.yaml). Required:
/// imu.{gyro_noise, accel_noise, gyro_walk, accel_walk, rate_hz} and lidars.N.T_imu_lidar; the
/// rest defaults to the values in options.h. With a camera section (CLIC): camera.{model, width,
/// height, intrinsics, T_imu_cam} are required too. Throws ConfigError on a missing or bad key.
#include "clic/common/config.h"
#include "clic/estimator/options.h"
#include "clic/estimator/session.h"

namespace clic::estimator {

EstimatorOptions LoadEstimatorOptions(const Config& cfg);

/// output.{map_voxel, max_map_points}; the output folder comes from the command line / node.
SessionOptions LoadSessionOptions(const Config& cfg, const std::string& out_dir);

}  // namespace clic::estimator
