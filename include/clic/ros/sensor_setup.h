#pragma once
/// The ROS side of a config: which topics carry the IMU and each LiDAR, and how each LiDAR's
/// clouds are stamped (shared by clic_offline and clic_node).
#include <string>
#include <vector>

#include "clic/common/config.h"
#include "clic/common/option_table.h"
#include "clic/ros/pointcloud_conversion.h"

namespace clic::ros_shell {

/// The ROS side of section imu.
#define CLIC_IMU_TOPIC_OPTIONS(X) X(req, std::string, topic, "", "", !x.empty(), "the sensor_msgs/Imu topic")

struct ImuTopicOptions {
  CLIC_IMU_TOPIC_OPTIONS(CLIC_OPTION_MEMBER)
  CLIC_OPTION_VISITOR(CLIC_IMU_TOPIC_OPTIONS)
};

/// The ROS side of each entry of lidars.
#define CLIC_LIDAR_TOPIC_OPTIONS(X)                                                                    \
  X(req, std::string, topic, "", "", !x.empty(), "the sensor_msgs/PointCloud2 topic")                \
  X(req, std::string, stamp, "scan_start", "", (OneOf(x, "scan_start", "scan_end")), "what the header stamp marks") \
  X(opt, double, scan_period, 0.1, "s", x > 0, "scan period (with scan_end the scan covers [stamp - period, stamp])") \
  X(opt, std::string, time_field, "", "", true, "per-point time field (\"\": detect from t, time, timestamp, offset_time, time_offset, ts)") \
  X(opt, std::string, time_unit, "", "", (OneOf(x, "", "s", "ms", "us", "ns")), "its unit (\"\": detect from the first cloud)") \
  X(opt, std::string, frame_id, "", "", true, "clic_node: the LiDAR's tf frame (\"\": lidar<N>)")

struct LidarTopicOptions {
  CLIC_LIDAR_TOPIC_OPTIONS(CLIC_OPTION_MEMBER)
  CLIC_OPTION_VISITOR(CLIC_LIDAR_TOPIC_OPTIONS)
};

/// The ROS side of section camera.
#define CLIC_CAMERA_TOPIC_OPTIONS(X)                                                                   \
  X(req, std::string, topic, "", "", !x.empty(), "the sensor_msgs/Image or CompressedImage topic")   \
  X(opt, std::string, compressed, "auto", "", (OneOf(x, "auto", "true", "false")), "CompressedImage (auto: if the topic ends in /compressed)") \
  X(opt, std::string, frame_id, "camera", "", !x.empty(), "clic_node: the camera's tf frame")

struct CameraTopicOptions {
  CLIC_CAMERA_TOPIC_OPTIONS(CLIC_OPTION_MEMBER)
  CLIC_OPTION_VISITOR(CLIC_CAMERA_TOPIC_OPTIONS)
};

struct SensorSetup {
  std::string imu_topic;
  std::vector<std::string> lidar_topics;
  std::vector<PointCloudOptions> lidars;
  std::vector<std::string> lidar_frames;  ///< lidars.N.frame_id (default lidar<N>)
  /// CLIC: camera.topic (empty without a camera section); CompressedImage if camera.compressed
  /// (auto: the topic ends in "/compressed"), else Image.
  std::string camera_topic;
  bool camera_compressed = false;
  std::string camera_frame = "camera";
  /// Every topic to read, IMU first.
  std::vector<std::string> Topics() const;
  /// Index of the LiDAR on `topic`, -1 if none.
  int LidarIndex(const std::string& topic) const;
};

/// Reads the sections above (imu, lidars, camera); throws ConfigError on a missing or bad key.
SensorSetup LoadSensorSetup(const Config& cfg);

}  // namespace clic::ros_shell
