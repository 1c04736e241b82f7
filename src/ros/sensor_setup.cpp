#include "clic/ros/sensor_setup.h"

#include "clic/common/options_loader.h"

namespace clic::ros_shell {

std::vector<std::string> SensorSetup::Topics() const {
  std::vector<std::string> t = {imu_topic};
  t.insert(t.end(), lidar_topics.begin(), lidar_topics.end());
  if (!camera_topic.empty()) t.push_back(camera_topic);
  return t;
}

int SensorSetup::LidarIndex(const std::string& topic) const {
  for (size_t i = 0; i < lidar_topics.size(); ++i) {
    if (lidar_topics[i] == topic) return static_cast<int>(i);
  }
  return -1;
}

SensorSetup LoadSensorSetup(const Config& cfg) {
  SensorSetup s;
  ImuTopicOptions imu;
  LoadOptions(cfg, "imu", &imu);
  s.imu_topic = imu.topic;
  const size_t n = cfg.Size("lidars");
  if (n == 0) throw ConfigError("config " + cfg.Source() + ": 'lidars' must list at least one LiDAR");
  for (size_t i = 0; i < n; ++i) {
    LidarTopicOptions l;
    LoadOptions(cfg, "lidars." + std::to_string(i), &l);
    s.lidar_topics.push_back(l.topic);
    s.lidar_frames.push_back(l.frame_id.empty() ? "lidar" + std::to_string(i) : l.frame_id);
    PointCloudOptions p;
    p.lidar_index = static_cast<int>(i);
    p.stamp = l.stamp == "scan_end" ? StampConvention::kScanEnd : StampConvention::kScanStart;
    p.scan_period_s = l.scan_period;
    p.time_field = l.time_field;
    p.time_unit = l.time_unit;
    s.lidars.push_back(p);
  }
  if (cfg.Has("camera")) {
    CameraTopicOptions c;
    LoadOptions(cfg, "camera", &c);
    s.camera_topic = c.topic;
    const std::string suffix = "/compressed";
    const bool ends = c.topic.size() >= suffix.size() && c.topic.compare(c.topic.size() - suffix.size(), suffix.size(), suffix) == 0;
    s.camera_compressed = c.compressed == "auto" ? ends : c.compressed == "true";
    s.camera_frame = c.frame_id;
  }
  return s;
}

}  // namespace clic::ros_shell
