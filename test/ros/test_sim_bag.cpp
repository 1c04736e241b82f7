// The simulated bags read back as the real datasets' bags are specified (../shared/DATASETS.md).
#include <geometry_msgs/PointStamped.h>
#include <gtest/gtest.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <sensor_msgs/CompressedImage.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/Imu.h>
#include <sensor_msgs/PointCloud2.h>

#include <cstring>
#include <filesystem>
#include <map>
#include <optional>
#include <opencv2/imgcodecs.hpp>

#include "clic/ros/sim_bag_writer.h"
#include "clic/ros/time_conversions.h"

namespace clic::ros_shell {
namespace {

constexpr double kDuration = 2.5;

struct Bag {
  sim::DatasetLayout layout;
  std::string path;
  int64_t base_ns = 0;
  std::optional<spline::CubicTrajectory> truth;
};

Bag Simulate(const std::string& layout, bool camera) {
  sim::SimulatorOptions o;
  o.layout = layout;
  o.scene = sim::ScenePreset::kHall;
  o.motion.kind = sim::MotionKind::kHandheld;
  o.motion.duration_s = kDuration;
  o.camera = camera;
  sim::Simulator sim;
  std::string error;
  EXPECT_TRUE(sim.Init(o, &error)) << error;
  Bag bag{sim.Layout(), (std::filesystem::temp_directory_path() / ("clic_test_" + layout + ".bag")).string(),
          o.start_stamp_ns, sim.GroundTruth()};
  SimBagWriter writer(bag.path, sim.Layout());
  sim.Run(&writer);
  writer.Close();
  return bag;
}

/// name -> (offset, datatype)
std::map<std::string, std::pair<uint32_t, uint8_t>> Fields(const sensor_msgs::PointCloud2& c) {
  std::map<std::string, std::pair<uint32_t, uint8_t>> f;
  for (const auto& field : c.fields) f[field.name] = {field.offset, field.datatype};
  return f;
}

template <typename T>
T Read(const sensor_msgs::PointCloud2& c, size_t i, uint32_t offset) {
  T v;
  std::memcpy(&v, c.data.data() + i * c.point_step + offset, sizeof(T));
  return v;
}

using sensor_msgs::PointField;

std::pair<uint32_t, uint8_t> F(uint32_t offset, uint8_t type) { return {offset, type}; }

TEST(SimBag, ViralLayoutMatchesTheNtuViralBags) {
  const Bag bag = Simulate("viral", true);
  rosbag::Bag in(bag.path);
  std::map<std::string, int> count;
  for (const rosbag::MessageInstance& m : rosbag::View(in)) {
    ++count[m.getTopic()];
    if (auto c = m.instantiate<sensor_msgs::PointCloud2>()) {
      const auto f = Fields(*c);
      EXPECT_EQ(f.at("x"), F(0, PointField::FLOAT32));
      EXPECT_EQ(f.at("intensity"), F(16, PointField::FLOAT32));
      EXPECT_EQ(f.at("t"), F(20, PointField::UINT32));
      EXPECT_EQ(f.at("reflectivity"), F(24, PointField::UINT16));
      EXPECT_EQ(f.at("ring"), F(26, PointField::UINT8));
      EXPECT_EQ(f.at("noise"), F(28, PointField::UINT16));
      EXPECT_EQ(f.at("range"), F(32, PointField::UINT32));
      EXPECT_EQ(c->point_step, 48u);
      EXPECT_EQ(c->height, 16u);
      EXPECT_EQ(c->width, 1024u);
      EXPECT_EQ(c->data.size(), static_cast<size_t>(c->row_step) * c->height);
      // Stamped at the scan end: t of the last column is ~0.1 s before the stamp.
      const uint32_t t_last = Read<uint32_t>(*c, 1023, 20);
      EXPECT_NEAR(t_last, 1e8 * 1023 / 1024, 1.0);
      const int64_t stamp_rel = ToNs(c->header.stamp) - bag.base_ns;
      const int64_t phase = m.getTopic() == "/os1_cloud_node1/points" ? 0 : 37000000;
      EXPECT_EQ((stamp_rel - phase) % 100000000, 0) << "stamp at the end of a 10 Hz scan";
      EXPECT_GE(m.getTime(), c->header.stamp);  // recorded after it ends
      EXPECT_EQ(c->header.frame_id, m.getTopic() == "/os1_cloud_node1/points" ? "os1_lidar1" : "os1_lidar2");
    }
    if (auto imu = m.instantiate<sensor_msgs::Imu>()) {
      EXPECT_EQ(imu->header.frame_id, "imu");
      EXPECT_EQ(imu->orientation_covariance[0], -1.0);
      if (ToNs(imu->header.stamp) - bag.base_ns < 1500000000) {
        // Standing still (slightly pitched): the accelerometer reads gravity, on -z (z down).
        const Eigen::Vector3d f(imu->linear_acceleration.x, imu->linear_acceleration.y, imu->linear_acceleration.z);
        EXPECT_NEAR(f.norm(), 9.81, 0.25);
        EXPECT_LT(f.z(), -9.4);
      }
    }
    if (auto img = m.instantiate<sensor_msgs::Image>()) {
      EXPECT_EQ(img->encoding, "mono8");
      EXPECT_EQ(img->width, 752u);
      EXPECT_EQ(img->height, 480u);
      EXPECT_EQ(img->step, 752u);
      EXPECT_EQ(img->header.frame_id, "left");
    }
    if (auto p = m.instantiate<geometry_msgs::PointStamped>()) {
      EXPECT_EQ(m.getTopic(), "/leica/pose/relative");
    }
  }
  EXPECT_NEAR(count["/imu/imu"], 385 * kDuration, 2);
  EXPECT_NEAR(count["/os1_cloud_node1/points"], 10 * kDuration, 1);
  EXPECT_NEAR(count["/os1_cloud_node2/points"], 10 * kDuration, 1);
  EXPECT_NEAR(count["/left/image_raw"], 10 * kDuration, 1);
  EXPECT_NEAR(count["/leica/pose/relative"], 20 * kDuration, 1);
  std::filesystem::remove(bag.path);
}

TEST(SimBag, NcdLayoutMatchesTheNewerCollegeBags) {
  const Bag bag = Simulate("ncd", false);
  rosbag::Bag in(bag.path);
  std::map<std::string, int> count;
  for (const rosbag::MessageInstance& m : rosbag::View(in)) {
    ++count[m.getTopic()];
    if (auto c = m.instantiate<sensor_msgs::PointCloud2>()) {
      EXPECT_EQ(c->height, 64u);
      EXPECT_EQ(c->width, 1024u);
      EXPECT_EQ(c->point_step, 48u);
      EXPECT_EQ(Read<uint32_t>(*c, 0, 20), 0u);  // t counts from the first column
      EXPECT_EQ((ToNs(c->header.stamp) - bag.base_ns) % 100000000, 0) << "stamp at the scan start";
      EXPECT_GE(m.getTime().toNSec(), c->header.stamp.toNSec() + 100000000);
    }
    if (auto imu = m.instantiate<sensor_msgs::Imu>()) {
      if (ToNs(imu->header.stamp) - bag.base_ns < 1500000000) {
        const Eigen::Vector3d f(imu->linear_acceleration.x, imu->linear_acceleration.y, imu->linear_acceleration.z);
        EXPECT_NEAR(f.norm(), 9.81, 0.25);
        EXPECT_GT(f.z(), 9.4);  // z up
      }
    }
  }
  EXPECT_NEAR(count["/os1_cloud_node/imu"], 100 * kDuration, 2);
  EXPECT_NEAR(count["/os1_cloud_node/points"], 10 * kDuration, 1);
  EXPECT_EQ(count.count("/camera/infra1/image_rect_raw"), 0u);  // --no-camera
  std::filesystem::remove(bag.path);
}

TEST(SimBag, LviLayoutMatchesTheLviSamBags) {
  const Bag bag = Simulate("lvi", true);
  rosbag::Bag in(bag.path);
  std::map<std::string, int> count;
  for (const rosbag::MessageInstance& m : rosbag::View(in)) {
    ++count[m.getTopic()];
    if (auto c = m.instantiate<sensor_msgs::PointCloud2>()) {
      const auto f = Fields(*c);
      EXPECT_EQ(f.at("intensity"), F(12, PointField::FLOAT32));
      EXPECT_EQ(f.at("ring"), F(16, PointField::UINT16));
      EXPECT_EQ(f.at("time"), F(18, PointField::FLOAT32));
      EXPECT_EQ(c->point_step, 22u);
      EXPECT_EQ(c->height, 1u);
      EXPECT_GT(c->width, 10000u);
      float t_min = 1.0f, t_max = -1.0f;
      for (size_t i = 0; i < c->width; ++i) {
        const float t = Read<float>(*c, i, 18);
        t_min = std::min(t_min, t);
        t_max = std::max(t_max, t);
        EXPECT_LT(Read<uint16_t>(*c, i, 16), 16);
      }
      EXPECT_GE(t_min, 0.0f);  // seconds after the stamp, the scan start
      EXPECT_LT(t_max, 0.1f);
      EXPECT_EQ(c->header.frame_id, "velodyne");
    }
    if (auto imu = m.instantiate<sensor_msgs::Imu>()) {
      EXPECT_EQ(imu->header.frame_id, "imu_link");
      EXPECT_GT(imu->orientation_covariance[0], 0.0);  // 9-axis: orientation present
      const Eigen::Quaterniond q(imu->orientation.w, imu->orientation.x, imu->orientation.y, imu->orientation.z);
      EXPECT_NEAR(q.norm(), 1.0, 1e-9);
      // LVI-SAM reads the LiDAR's attitude as q * extrinsicRPY^-1: it must be the true R_w_lidar.
      Eigen::Matrix3d ext_rpy;
      ext_rpy << 0, 1, 0, -1, 0, 0, 0, 0, 1;
      const Eigen::Matrix3d R_w_lidar = q.toRotationMatrix() * ext_rpy.transpose();
      const Eigen::Matrix3d truth = bag.truth->Rotation(ToNs(imu->header.stamp) - bag.base_ns)->toRotationMatrix() *
                                    bag.layout.lidars[0].T_imu_lidar.linear();
      EXPECT_LT((R_w_lidar - truth).norm(), 1e-9);
    }
    if (auto img = m.instantiate<sensor_msgs::CompressedImage>()) {
      const cv::Mat decoded = cv::imdecode(img->data, cv::IMREAD_UNCHANGED);
      EXPECT_EQ(decoded.cols, 720);
      EXPECT_EQ(decoded.rows, 540);
      EXPECT_EQ(decoded.channels(), 1);
    }
  }
  EXPECT_NEAR(count["/imu_raw"], 500 * kDuration, 2);
  EXPECT_NEAR(count["/points_raw"], 10 * kDuration, 1);
  EXPECT_NEAR(count["/camera/image_raw/compressed"], 20 * kDuration, 1);
  std::filesystem::remove(bag.path);
}

}  // namespace
}  // namespace clic::ros_shell
