#pragma once
/// Writes the simulator's measurements into a rosbag in the datasets' own message layouts:
/// sensor_msgs/Imu, PointCloud2 (Ouster OS1 legacy or Velodyne XYZIRT fields), Image (mono8) or
/// CompressedImage (JPEG), geometry_msgs/PointStamped for a prism tracker.
#include <rosbag/bag.h>

#include <map>
#include <string>

#include "clic/sim/simulator.h"

namespace clic::ros_shell {

class SimBagWriter : public sim::SimSink {
 public:
  /// Opens `path` for writing; throws rosbag::BagException if it cannot.
  SimBagWriter(const std::string& path, const sim::DatasetLayout& layout);
  ~SimBagWriter() override;

  void Imu(const sim::ImuSample& s, int64_t stamp_ns, int64_t record_ns) override;
  void Lidar(const sim::LidarScan& scan, int64_t stamp_ns, int64_t record_ns) override;
  void Image(const sim::ImageFrame& frame, int64_t stamp_ns, int64_t record_ns) override;
  void Prism(const Eigen::Vector3d& p_w, int64_t stamp_ns, int64_t record_ns) override;

  /// Messages written per topic.
  const std::map<std::string, int64_t>& Counts() const { return counts_; }
  void Close();

 private:
  rosbag::Bag bag_;
  sim::DatasetLayout layout_;
  std::map<std::string, int64_t> counts_;
};

}  // namespace clic::ros_shell
