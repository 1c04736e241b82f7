#pragma once
/// The ROS side of a config: which topics carry the IMU and each LiDAR, and how each LiDAR's
/// clouds are stamped (shared by clic_offline and clic_node).
#include <string>
#include <vector>

#include "clic/common/config.h"
#include "clic/ros/pointcloud_conversion.h"

namespace clic::ros_shell {

struct SensorSetup {
  std::string imu_topic;
  std::vector<std::string> lidar_topics;
  std::vector<PointCloudOptions> lidars;
  /// CLIC: camera.topic (empty without a camera section); CompressedImage if camera.compressed
  /// (default: the topic ends in "/compressed"), else Image.
  std::string camera_topic;
  bool camera_compressed = false;
  std::string camera_frame = "camera";
  /// Every topic to read, IMU first.
  std::vector<std::string> Topics() const;
  /// Index of the LiDAR on `topic`, -1 if none.
  int LidarIndex(const std::string& topic) const;
};

/// Reads imu.topic and lidars.N.{topic, stamp (scan_start | scan_end), scan_period, time_field,
/// time_unit} and camera.{topic, compressed, frame_id}; throws ConfigError on a missing or bad key.
SensorSetup LoadSensorSetup(const Config& cfg);

}  // namespace clic::ros_shell
