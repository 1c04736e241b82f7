#pragma once
/// Loop detection (paper Sec. V-C3, after CLINS): among the past keyscans, the nearest to the
/// current one by estimated position within a search radius, older than a minimum time and index
/// gap; verified by point-to-plane ICP of the current keyscan against a submap of the keyscans
/// around the candidate, accepted below a fitness threshold, with enough of its points on the
/// submap's planes, and with a correction the odometry's drift can explain.
///
/// ICP here is the estimator's own point-to-plane association (lidar::LocalMap::FindPlane: a
/// plane fit of the k nearest map points with a planarity check) with a 6-DoF Gauss-Newton step
/// per iteration, rather than PCL's registration: the same association the odometry is tuned on,
/// no PCL build dependency, and a plane fit that refuses scan lines and corners.
#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

namespace clic::loop {

struct LoopOptions {
  bool enable = false;
  /// A candidate: the nearest past keyscan within this distance (m) of the current one ...
  double search_radius = 10.0;
  /// ... at least this much older (s) and this many keyscans back.
  double min_time_gap_s = 30.0;
  int min_index_gap = 50;
  /// At most one verification per this interval (s of data), and none within it after a loop.
  double min_interval_s = 5.0;
  /// Submap: the keyscans within this many indices of the candidate.
  int submap_half_width = 10;
  /// Keyscans are stored downsampled to this voxel (m) in their own frame.
  double keyscan_voxel = 0.4;
  /// ICP: iterations, the plane fit (as lidar::LocalMapOptions) and the residual gate (m).
  int icp_iterations = 30;
  int knn = 5;
  double max_neighbor_distance = 1.0;
  double plane_threshold = 0.1;
  double icp_max_residual = 0.5;
  /// Accepted if the RMS point-to-plane distance of the inliers is below this (m) ...
  double fitness_threshold = 0.1;
  /// ... with at least this fraction of the current keyscan's points on submap planes ...
  double min_inlier_ratio = 0.4;
  /// ... whose planes constrain every direction: the smallest eigenvalue of the inliers' mean
  /// n n^T (translation), and of their mean (p x n)(p x n)^T over the mean |p|^2 (rotation), at
  /// least this (a match of the ground alone constrains neither x, y nor yaw) ...
  double min_constraint = 0.02;
  /// ... and a correction of the current pose no larger than this (m, rad) plus this fraction of
  /// the distance travelled since the candidate (what odometry drift can explain).
  double max_correction_m = 1.0;
  double max_correction_rad = 0.1;
  double max_correction_per_m = 0.05;
  /// Pose graph: odometry edges' sigmas per metre travelled (and a floor), the loop edge's.
  double odometry_sigma_m = 0.01;
  double odometry_sigma_rad = 0.001;
  double loop_sigma_m = 0.05;
  double loop_sigma_rad = 0.005;
  /// ... except about the horizontal axes (tilt):
  /// the IMU's gravity knows those better than a registration of scans taken from elsewhere,
  /// whose tilt a miscalibrated LiDAR biases (measured: 5 mrad, a 0.15 m swing of a 300 m loop).
  double loop_sigma_tilt_rad = 0.1;
  /// The correction runs on its own thread while the odometry goes on (false: in line, at once).
  bool async = true;
};

/// A keyscan: its end time, the IMU pose then, its points (IMU frame, deskewed, downsampled) and
/// the path length travelled up to it.
struct Keyscan {
  int64_t t_ns = 0;
  Eigen::Isometry3d T_w_i = Eigen::Isometry3d::Identity();
  std::shared_ptr<const std::vector<Eigen::Vector3f>> points_i;
  double path_m = 0.0;
};

/// A keyscan's points in the world frame, at its pose.
std::vector<Eigen::Vector3d> WorldPoints(const Keyscan& keyscan);

/// The candidate for keyscan `current`: the index of the nearest older keyscan by position within
/// the search radius and the gaps; nullopt if there is none.
std::optional<int> FindCandidate(const std::vector<Keyscan>& keyscans, int current, const LoopOptions& o);

struct IcpResult {
  bool accepted = false;
  Eigen::Isometry3d T_w_i = Eigen::Isometry3d::Identity();  ///< the current keyscan's aligned pose
  double rms = 0.0;            ///< of the inliers' point-to-plane distances (m)
  double inlier_ratio = 0.0;   ///< of the keyscan's points
  double correction_m = 0.0, correction_rad = 0.0;  ///< aligned vs estimated pose
  double constraint = 0.0;     ///< the weaker of the two (LoopOptions::min_constraint)
  int iterations = 0;
  const char* reason = "";     ///< why it was refused
};

/// Aligns keyscans[current] to the submap around keyscans[match] (their estimated poses) starting
/// from the current keyscan's estimated pose, and decides.
IcpResult VerifyLoop(const std::vector<Keyscan>& keyscans, int current, int match, const LoopOptions& o);

}  // namespace clic::loop
