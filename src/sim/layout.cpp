#include "clic/sim/layout.h"

#include <cmath>

namespace clic::sim {
namespace {

Eigen::Isometry3d Pose(const Eigen::Matrix3d& R, const Eigen::Vector3d& t) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = R;
  T.translation() = t;
  return T;
}

Eigen::Matrix3d Rows(double a, double b, double c, double d, double e, double f, double g, double h, double i) {
  Eigen::Matrix3d m;
  m << a, b, c, d, e, f, g, h, i;
  return m;
}

/// NTU VIRAL: two OS1-16 stamped at the scan end, VN100 (z down) at 385 Hz, a 752x480 camera.
DatasetLayout Viral() {
  DatasetLayout l;
  l.name = "viral";
  l.imu = {"/imu/imu", "imu", 385.0, 6.1e-5, 3.4e-6, 1.4e-3, 3.9e-4, false, Eigen::Matrix3d::Identity()};
  LidarSpec h;
  h.model = LidarModel::kOs1_16;
  h.topic = "/os1_cloud_node1/points";
  h.frame_id = "os1_lidar1";
  h.T_imu_lidar = Pose(Eigen::Matrix3d::Identity(), Eigen::Vector3d(-0.050, 0.0, 0.055));
  h.stamp_at_end = true;
  h.max_range = 120.0;
  h.min_range = 0.8;
  h.range_noise = 0.02;
  LidarSpec v = h;
  v.topic = "/os1_cloud_node2/points";
  v.frame_id = "os1_lidar2";
  v.T_imu_lidar = Pose(Rows(-1, 0, 0, 0, 0, 1, 0, 1, 0), Eigen::Vector3d(-0.550, 0.030, 0.050));
  v.phase_s = 0.037;  // the two sensors are not synchronized
  l.lidars = {h, v};
  l.camera.topic = "/left/image_raw";
  l.camera.frame_id = "left";
  l.camera.params = {"pinhole-radtan", 752, 480,
                     {431.3364265799752, 432.7527965378035, 354.8956286992647, 232.5508916495161,
                      -0.300267420221178, 0.090544063693053, 3.330220891093334e-05, 8.989607188457415e-05}};
  l.camera.rate_hz = 10.0;
  l.camera.T_imu_cam = Pose(Rows(0.02183084, -0.01312053, 0.99967558, 0.99975965, 0.00230088, -0.02180248,
                                 -0.00201407, 0.99991127, 0.01316761),
                            Eigen::Vector3d(0.00552943, -0.12431302, 0.01614686));
  l.prism = PrismSpec{"/leica/pose/relative", "leica", 20.0, Eigen::Vector3d(-0.2937, -0.0123, -0.2731)};
  l.T_platform_imu = Pose(Eigen::Vector3d(1, -1, -1).asDiagonal(), Eigen::Vector3d::Zero());  // FRD IMU
  return l;
}

/// Newer College: OS1-64 stamped at the scan start, its internal IMU (z up) at 100 Hz, a D435i infra1.
DatasetLayout Ncd() {
  DatasetLayout l;
  l.name = "ncd";
  l.imu = {"/os1_cloud_node/imu", "os1_imu", 100.0, 2e-4, 4e-6, 1.2e-3, 1e-4, false, Eigen::Matrix3d::Identity()};
  LidarSpec s;
  s.model = LidarModel::kOs1_64;
  s.topic = "/os1_cloud_node/points";
  s.frame_id = "os1_lidar";
  s.T_imu_lidar = Pose(Eigen::Vector3d(-1, -1, 1).asDiagonal(), Eigen::Vector3d(-0.006253, 0.011775, -0.028535));
  s.stamp_at_end = false;
  s.max_range = 120.0;
  s.min_range = 0.8;
  s.range_noise = 0.02;
  l.lidars = {s};
  l.camera.topic = "/camera/infra1/image_rect_raw";
  l.camera.frame_id = "camera_infra1_optical_frame";
  l.camera.params = {"pinhole", 848, 480, {431.3873911369959, 430.2496176152663, 427.4407802012019, 238.52694867508183}};
  l.camera.rate_hz = 30.0;
  l.camera.T_imu_cam = Pose(Rows(0.70992163, 0.02460003, 0.70385092, -0.70414167, 0.00493623, 0.71004236,
                                 0.01399269, -0.99968519, 0.02082624),
                            Eigen::Vector3d(0.04249269, 0.06466842, -0.01845775));
  // The handheld device's forward direction is the camera's optical axis, 45 deg from the IMU x axis.
  const double yaw = std::atan2(0.71004236, 0.70385092);
  l.T_platform_imu = Pose(Eigen::AngleAxisd(-yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix(), Eigen::Vector3d::Zero());
  return l;
}

/// LVI-SAM dataset: VLP-16 stamped at the scan start, a 9-axis Microstrain (z down) at 500 Hz with
/// an orientation, a fisheye (MEI) camera as JPEG.
DatasetLayout Lvi() {
  DatasetLayout l;
  l.name = "lvi";
  l.imu = {"/imu_raw", "imu_link", 500.0, 1e-3, 2e-6, 8e-3, 5e-5, true, Rows(0, 1, 0, -1, 0, 0, 0, 0, 1)};
  LidarSpec s;
  s.model = LidarModel::kVlp16;
  s.topic = "/points_raw";
  s.frame_id = "velodyne";
  // LVI-SAM's extrinsicRot maps IMU axes to LiDAR axes; it is its own inverse.
  s.T_imu_lidar = Pose(Eigen::Vector3d(-1, 1, -1).asDiagonal(), Eigen::Vector3d::Zero());
  s.stamp_at_end = false;
  s.max_range = 100.0;
  s.min_range = 0.5;
  s.range_noise = 0.03;
  l.lidars = {s};
  l.camera.topic = "/camera/image_raw/compressed";
  l.camera.frame_id = "camera";
  l.camera.params = {"mei", 720, 540,
                     {1.9926618269451453, -0.0399258932468764, 0.15160828121223818, 0.00017756967825777937,
                      -0.0011531239076798612, 669.8940458885896, 669.1450614220616, 377.9459252967363,
                      279.63655686698144}};
  l.camera.rate_hz = 20.0;
  l.camera.compressed = true;
  l.camera.mask_radius = 320.0;
  // LVI-SAM's params_camera.yaml: camera to IMU.
  l.camera.T_imu_cam = Pose(Rows(0, 0, -1, -1, 0, 0, 0, 1, 0),
                            Eigen::Vector3d(0.006422381632411965, 0.019939800449065116, 0.03364235163589248));
  l.T_platform_imu = Pose(Eigen::Vector3d(-1, 1, -1).asDiagonal(), Eigen::Vector3d::Zero());  // LiDAR = platform
  return l;
}

}  // namespace

bool MakeLayout(const std::string& name, DatasetLayout* layout) {
  if (name == "viral") *layout = Viral();
  else if (name == "ncd") *layout = Ncd();
  else if (name == "lvi") *layout = Lvi();
  else return false;
  return true;
}

}  // namespace clic::sim
