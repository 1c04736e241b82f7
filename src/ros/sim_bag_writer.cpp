#include "clic/ros/sim_bag_writer.h"

#include <geometry_msgs/PointStamped.h>
#include <sensor_msgs/CompressedImage.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/Imu.h>
#include <sensor_msgs/PointCloud2.h>

#include <cstring>
#include <opencv2/imgcodecs.hpp>

#include "clic/ros/time_conversions.h"

namespace clic::ros_shell {
namespace {

using sensor_msgs::PointField;

void AddField(sensor_msgs::PointCloud2* cloud, const std::string& name, uint32_t offset, uint8_t type) {
  PointField f;
  f.name = name;
  f.offset = offset;
  f.datatype = type;
  f.count = 1;
  cloud->fields.push_back(f);
}

template <typename T>
void Put(uint8_t* dst, T value) {
  std::memcpy(dst, &value, sizeof(T));
}

/// Ouster OS1 (ouster_example 1.x driver): x y z _ intensity t reflectivity ring _ noise _ range,
/// 48 bytes a point, organized rows = rings, missing returns all zero. A labelled scan also has
/// the ground truth "label" (uint8: 0 static, 1 vegetation, 2 moving) in the padding byte 27.
void FillOuster(const sim::LidarScan& scan, sensor_msgs::PointCloud2* cloud) {
  AddField(cloud, "x", 0, PointField::FLOAT32);
  AddField(cloud, "y", 4, PointField::FLOAT32);
  AddField(cloud, "z", 8, PointField::FLOAT32);
  AddField(cloud, "intensity", 16, PointField::FLOAT32);
  AddField(cloud, "t", 20, PointField::UINT32);
  AddField(cloud, "reflectivity", 24, PointField::UINT16);
  AddField(cloud, "ring", 26, PointField::UINT8);
  AddField(cloud, "noise", 28, PointField::UINT16);
  AddField(cloud, "range", 32, PointField::UINT32);
  if (scan.labelled) AddField(cloud, "label", 27, PointField::UINT8);
  cloud->point_step = 48;
  cloud->height = scan.height;
  cloud->width = scan.width;
  cloud->is_dense = true;
  cloud->data.assign(static_cast<size_t>(cloud->point_step) * scan.points.size(), 0);
  for (size_t i = 0; i < scan.points.size(); ++i) {
    const sim::LidarPoint& p = scan.points[i];
    uint8_t* d = cloud->data.data() + i * cloud->point_step;
    Put(d + 0, p.p.x());
    Put(d + 4, p.p.y());
    Put(d + 8, p.p.z());
    Put(d + 16, p.intensity);
    Put(d + 20, static_cast<uint32_t>(p.t_ns - scan.start_ns));  // ns since the first column
    Put(d + 24, p.reflectivity);
    Put(d + 26, static_cast<uint8_t>(p.ring));
    Put(d + 28, p.ambient);
    Put(d + 32, p.range_mm);
    if (scan.labelled) Put(d + 27, static_cast<uint8_t>(p.label));
  }
}

/// Velodyne (velodyne_pointcloud XYZIRT): packed x y z intensity ring(uint16) time(float32, s after
/// the header stamp), 22 bytes a point, unorganized, no-returns dropped. A labelled scan has a
/// 23rd byte, the ground truth "label" (uint8: 0 static, 1 vegetation, 2 moving).
void FillVelodyne(const sim::LidarScan& scan, int64_t scan_stamp_true_ns, sensor_msgs::PointCloud2* cloud) {
  AddField(cloud, "x", 0, PointField::FLOAT32);
  AddField(cloud, "y", 4, PointField::FLOAT32);
  AddField(cloud, "z", 8, PointField::FLOAT32);
  AddField(cloud, "intensity", 12, PointField::FLOAT32);
  AddField(cloud, "ring", 16, PointField::UINT16);
  AddField(cloud, "time", 18, PointField::FLOAT32);
  if (scan.labelled) AddField(cloud, "label", 22, PointField::UINT8);
  cloud->point_step = scan.labelled ? 23 : 22;
  cloud->height = 1;
  cloud->width = static_cast<uint32_t>(scan.points.size());
  cloud->is_dense = true;
  cloud->data.assign(static_cast<size_t>(cloud->point_step) * scan.points.size(), 0);
  for (size_t i = 0; i < scan.points.size(); ++i) {
    const sim::LidarPoint& p = scan.points[i];
    uint8_t* d = cloud->data.data() + i * cloud->point_step;
    Put(d + 0, p.p.x());
    Put(d + 4, p.p.y());
    Put(d + 8, p.p.z());
    Put(d + 12, p.intensity);
    Put(d + 16, p.ring);
    Put(d + 18, static_cast<float>(NsToSec(p.t_ns - scan_stamp_true_ns)));
    if (scan.labelled) Put(d + 22, static_cast<uint8_t>(p.label));
  }
}

}  // namespace

SimBagWriter::SimBagWriter(const std::string& path, const sim::DatasetLayout& layout) : layout_(layout) {
  bag_.open(path, rosbag::bagmode::Write);
}

SimBagWriter::~SimBagWriter() { Close(); }

void SimBagWriter::Close() {
  if (bag_.isOpen()) bag_.close();
}

void SimBagWriter::Imu(const sim::ImuSample& s, int64_t stamp_ns, int64_t record_ns) {
  const sim::ImuSpec& spec = layout_.imu;
  sensor_msgs::Imu msg;
  msg.header.stamp = FromNs(stamp_ns);
  msg.header.frame_id = spec.frame_id;
  msg.angular_velocity.x = s.gyro.x();
  msg.angular_velocity.y = s.gyro.y();
  msg.angular_velocity.z = s.gyro.z();
  msg.linear_acceleration.x = s.accel.x();
  msg.linear_acceleration.y = s.accel.y();
  msg.linear_acceleration.z = s.accel.z();
  const double gv = spec.gyro_noise * spec.gyro_noise * spec.rate_hz;
  const double av = spec.accel_noise * spec.accel_noise * spec.rate_hz;
  for (int i = 0; i < 3; ++i) {
    msg.angular_velocity_covariance[4 * i] = gv;
    msg.linear_acceleration_covariance[4 * i] = av;
  }
  if (spec.with_orientation) {
    msg.orientation.x = s.orientation.x();
    msg.orientation.y = s.orientation.y();
    msg.orientation.z = s.orientation.z();
    msg.orientation.w = s.orientation.w();
    for (int i = 0; i < 3; ++i) msg.orientation_covariance[4 * i] = 1e-4;
  } else {
    msg.orientation_covariance[0] = -1.0;  // REP-145: no orientation estimate
  }
  bag_.write(spec.topic, FromNs(record_ns), msg);
  ++counts_[spec.topic];
}

void SimBagWriter::Lidar(const sim::LidarScan& scan, int64_t stamp_ns, int64_t record_ns) {
  const sim::LidarSpec& spec = layout_.lidars.at(scan.lidar);
  sensor_msgs::PointCloud2 cloud;
  cloud.header.stamp = FromNs(stamp_ns);
  cloud.header.frame_id = spec.frame_id;
  cloud.is_bigendian = false;
  if (spec.model == sim::LidarModel::kVlp16) {
    // Point times are relative to the header stamp (the scan start in true time).
    FillVelodyne(scan, spec.stamp_at_end ? scan.end_ns : scan.start_ns, &cloud);
  } else {
    FillOuster(scan, &cloud);
  }
  cloud.row_step = cloud.point_step * cloud.width;
  bag_.write(spec.topic, FromNs(record_ns), cloud);
  ++counts_[spec.topic];
}

void SimBagWriter::Image(const sim::ImageFrame& frame, int64_t stamp_ns, int64_t record_ns) {
  const sim::CameraSpec& spec = layout_.camera;
  if (spec.compressed) {
    sensor_msgs::CompressedImage msg;
    msg.header.stamp = FromNs(stamp_ns);
    msg.header.frame_id = spec.frame_id;
    msg.format = "mono8; jpeg compressed mono8";
    const cv::Mat img(frame.height, frame.width, CV_8UC1, const_cast<uint8_t*>(frame.pixels.data()));
    cv::imencode(".jpg", img, msg.data, {cv::IMWRITE_JPEG_QUALITY, spec.jpeg_quality});
    bag_.write(spec.topic, FromNs(record_ns), msg);
  } else {
    sensor_msgs::Image msg;
    msg.header.stamp = FromNs(stamp_ns);
    msg.header.frame_id = spec.frame_id;
    msg.height = frame.height;
    msg.width = frame.width;
    msg.encoding = "mono8";
    msg.is_bigendian = 0;
    msg.step = frame.width;
    msg.data = frame.pixels;
    bag_.write(spec.topic, FromNs(record_ns), msg);
  }
  ++counts_[spec.topic];
}

void SimBagWriter::Prism(const Eigen::Vector3d& p_w, int64_t stamp_ns, int64_t record_ns) {
  geometry_msgs::PointStamped msg;
  msg.header.stamp = FromNs(stamp_ns);
  msg.header.frame_id = layout_.prism->frame_id;
  msg.point.x = p_w.x();
  msg.point.y = p_w.y();
  msg.point.z = p_w.z();
  bag_.write(layout_.prism->topic, FromNs(record_ns), msg);
  ++counts_[layout_.prism->topic];
}

}  // namespace clic::ros_shell
