#include "clic/ros/sensor_setup.h"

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
  s.imu_topic = cfg.Require<std::string>("imu.topic");
  const size_t n = cfg.Size("lidars");
  if (n == 0) throw ConfigError("config " + cfg.Source() + ": 'lidars' must list at least one LiDAR");
  for (size_t i = 0; i < n; ++i) {
    const std::string key = "lidars." + std::to_string(i) + ".";
    s.lidar_topics.push_back(cfg.Require<std::string>(key + "topic"));
    PointCloudOptions p;
    p.lidar_index = static_cast<int>(i);
    const std::string stamp = cfg.Require<std::string>(key + "stamp");
    if (stamp == "scan_start") {
      p.stamp = StampConvention::kScanStart;
    } else if (stamp == "scan_end") {
      p.stamp = StampConvention::kScanEnd;
    } else {
      throw ConfigError("config " + cfg.Source() + ": '" + key + "stamp' is '" + stamp +
                        "'; expected scan_start or scan_end");
    }
    p.scan_period_s = cfg.Get(key + "scan_period", 0.1);
    p.time_field = cfg.Get<std::string>(key + "time_field", "");
    p.time_unit = cfg.Get<std::string>(key + "time_unit", "");
    s.lidars.push_back(p);
  }
  if (cfg.Has("camera")) {
    s.camera_topic = cfg.Require<std::string>("camera.topic");
    const std::string suffix = "/compressed";
    const bool ends = s.camera_topic.size() >= suffix.size() &&
                      s.camera_topic.compare(s.camera_topic.size() - suffix.size(), suffix.size(), suffix) == 0;
    s.camera_compressed = cfg.Get("camera.compressed", ends);
    s.camera_frame = cfg.Get("camera.frame_id", s.camera_frame);
  }
  return s;
}

}  // namespace clic::ros_shell
