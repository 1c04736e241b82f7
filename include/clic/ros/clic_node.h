#pragma once
/// clic_node: the live estimator. Subscribes to the IMU, every configured LiDAR and (CLIC) the
/// camera, orders their messages in a MessageCache and drives the same Session as clic_offline;
/// publishes odometry (every IMU sample, predicted past the last solved window, and every
/// window), the path, tf (map -> odom -> base, base -> sensors), the current deskewed scan, the
/// local map and (CLIC) the visual landmarks and the tracked image; saves trajectory.tum (as it
/// goes), timing.json and map.pcd at shutdown and on ~save_map.
#include <nav_msgs/Path.h>
#include <ros/ros.h>
#include <sensor_msgs/CompressedImage.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/Imu.h>
#include <sensor_msgs/PointCloud2.h>
#include <std_srvs/Trigger.h>
#include <tf2_ros/static_transform_broadcaster.h>
#include <tf2_ros/transform_broadcaster.h>

#include <chrono>
#include <deque>
#include <memory>
#include <optional>
#include <variant>

#include "clic/common/message_cache.h"
#include "clic/estimator/session.h"
#include "clic/ros/sensor_setup.h"

namespace clic::ros_shell {

/// Config section ros: the node's frames and publishing (REP-105: map -> odom -> base_link).
#define CLIC_NODE_OPTIONS(X)                                                                           \
  X(opt, std::string, map_frame, "map", "", !x.empty(), "the world frame of the trajectory")         \
  X(opt, std::string, odom_frame, "odom", "", !x.empty(), "the odometry frame: map -> odom is a static identity (a loop correction moves the odometry itself)") \
  X(opt, std::string, base_frame, "base_link", "", !x.empty(), "the IMU's frame")                    \
  X(opt, double, cache_delay_s, 0.02, "s", x >= 0, "jitter tolerance of the message cache")          \
  X(opt, double, map_publish_period_s, 1.0, "s", x > 0, "the local map is published this often ...") \
  X(opt, double, map_publish_voxel, 0.5, "m", x > 0, "... voxel-filtered to this")                  \
  X(opt, bool, publish_imu_rate_odometry, true, "", true, "publish ~odometry at the IMU rate (predicted past the last window)")

struct NodeOptions {
  CLIC_NODE_OPTIONS(CLIC_OPTION_MEMBER)
  CLIC_OPTION_VISITOR(CLIC_NODE_OPTIONS)
  std::vector<std::string> lidar_frames;  ///< lidars.N.frame_id
};

/// Reads section ros (the frames of the LiDARs come from the sensor setup).
NodeOptions LoadNodeOptions(const Config& cfg, const SensorSetup& setup);

class ClicNode {
 public:
  /// Reads ~config_file (required), ~out, and every other private parameter as a config
  /// override (~estimator/eta -> estimator.eta). Throws std::runtime_error / ConfigError on a bad
  /// config (the caller logs it and exits).
  ClicNode(ros::NodeHandle nh, ros::NodeHandle pnh);
  ~ClicNode();
  /// Flushes the cache and writes every output (idempotent).
  void Finish();
  /// Wall time of the last message received (for an idle shutdown).
  std::chrono::steady_clock::time_point LastMessage() const { return last_message_; }
  bool ReceivedData() const { return received_; }

 private:
  using Item = std::variant<ImuSample, LidarScan, Image>;
  void OnImu(const sensor_msgs::Imu::ConstPtr& msg);
  void OnImage(const sensor_msgs::Image::ConstPtr& msg);
  void OnCompressedImage(const sensor_msgs::CompressedImage::ConstPtr& msg);
  void PushImage(Image image);
  /// Draws the newest tracked frame on its image (kept among the recent ones: with the front end
  /// on its own thread, the frame of an image arrives a little later).
  void PublishVisual(const Image& image);
  std::deque<Image> recent_images_;
  int64_t drawn_ns_ = -1;
  void OnCloud(int lidar, const sensor_msgs::PointCloud2::ConstPtr& msg);
  void Drain(bool flush);
  /// After a Process() that solved windows: the window's odometry, the path, the scan, landmarks.
  void PublishWindow(const estimator::Session::Update& u);
  void PublishPredicted(const ImuSample& imu);
  void PublishMap(const ros::TimerEvent&);
  bool SaveMap(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res);
  void SendStaticTransforms(const estimator::EstimatorOptions& options);

  ros::NodeHandle nh_, pnh_;
  Logger log_;
  NodeOptions node_;
  SensorSetup setup_;
  std::string out_dir_;
  std::unique_ptr<estimator::Session> session_;
  std::vector<PointCloudConverter> converters_;
  std::unique_ptr<MessageCache<Item>> cache_;
  ros::Subscriber imu_sub_, image_sub_;
  std::vector<ros::Subscriber> lidar_subs_;
  ros::Publisher odom_pub_, window_odom_pub_, path_pub_, scan_pub_, map_pub_, landmarks_pub_, tracked_pub_, loops_pub_;
  ros::Publisher degeneracy_pub_;  ///< ~degeneracy: the LiDAR's unconstrained direction (a line), or DELETE
  bool degeneracy_shown_ = false;
  ros::ServiceServer save_map_srv_;
  ros::Timer map_timer_;
  tf2_ros::TransformBroadcaster tf_;
  tf2_ros::StaticTransformBroadcaster static_tf_;
  nav_msgs::Path path_;
  int64_t newest_state_ns_ = -1;  ///< the newest solved window's end (the map's stamp); -1: none
  /// A loop moved the past: the path from the corrected trajectory, and the loops as markers.
  void PublishLoops();
  /// After a window: a line through the newest position along the direction the LiDAR leaves
  /// unconstrained (health.degenerate_ratio), or its deletion once every direction is constrained again.
  void PublishDegeneracy(const estimator::Session::Update& u);
  int64_t published_scan_end_ = 0;
  double busy_s_ = 0.0;
  bool finished_ = false, received_ = false;
  std::chrono::steady_clock::time_point last_message_ = std::chrono::steady_clock::now();
};

}  // namespace clic::ros_shell
