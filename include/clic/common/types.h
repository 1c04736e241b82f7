#pragma once
/// Plain measurement structs the core takes (the ROS shell converts messages into them).
/// Times are int64 nanoseconds on one clock: the LiDAR's (the time base of the estimator).
#include <Eigen/Core>
#include <cstdint>
#include <vector>

namespace clic {

/// One IMU sample in the IMU frame (the estimator's body frame).
struct ImuSample {
  int64_t t_ns = 0;
  Eigen::Vector3d gyro = Eigen::Vector3d::Zero();   ///< rad/s
  Eigen::Vector3d accel = Eigen::Vector3d::Zero();  ///< m/s^2, specific force
};

/// One LiDAR return in the LiDAR frame with its own absolute time.
struct LidarPoint {
  Eigen::Vector3f p = Eigen::Vector3f::Zero();
  float intensity = 0.0f;
  int64_t t_ns = 0;
  uint16_t ring = 0;
  /// Column within the ring (organized clouds: the column index; else the point's order in its
  /// ring), for neighbourhoods along the scan line.
  uint32_t column = 0;
};

/// One sweep of one LiDAR. Points keep the sensor's order; invalid returns (NaN, zero range)
/// are already removed.
struct LidarScan {
  int lidar = 0;          ///< index of the LiDAR in the config
  int64_t start_ns = 0;   ///< time of the first column
  int64_t end_ns = 0;     ///< time of the last point (>= every point's t_ns)
  int rings = 0;          ///< number of rings (beams), 0 if unknown
  std::vector<LidarPoint> points;
};

/// One grey image (mono8, row-major) with its stamp on the camera's clock. Or, with `compressed`
/// set, the encoded image (JPEG, PNG; width, height and data are then left empty): the estimator
/// decodes it where it tracks it (the front end's thread), not on the caller's.
struct Image {
  int64_t t_ns = 0;
  int width = 0;
  int height = 0;
  std::vector<uint8_t> data;
  std::vector<uint8_t> compressed;
};

}  // namespace clic
