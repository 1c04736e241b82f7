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

#include "clic/common/option_table.h"

namespace clic::loop {

/// Config section loop. min_constraint: the smallest eigenvalue of the inliers' mean n n^T
/// (translation), and of their mean (p x n)(p x n)^T over the mean |p|^2 (rotation), at least
/// this (a match of the ground alone constrains neither x, y nor yaw). loop_sigma_tilt_rad: the
/// IMU's gravity knows the horizontal axes better than a registration of scans taken from
/// elsewhere, whose tilt a miscalibrated LiDAR biases (measured: 5 mrad, a 0.15 m swing of a 300 m
/// loop). min_correction_m/_rad: where the odometry has not drifted, the ICP's corrections are its
/// own noise (1.3-2 cm rms measured on a two-lap drive with exact beams) and applying them makes the
/// trajectory worse; a loop is applied once the drift it measures is beyond that. The ICP's plane
/// fit (knn, max_neighbor_distance, plane_threshold) is the local map's.
#define CLIC_LOOP_OPTIONS(X)                                                                           \
  X(opt, bool, enable, false, "", true, "loop closure (off in the paper's configs)")                  \
  X(opt, double, search_radius, 10.0, "m", x > 0, "a candidate: the nearest past keyscan within this ...") \
  X(opt, double, min_time_gap_s, 30.0, "s", x >= 0, "... at least this much older ...")               \
  X(opt, int, min_index_gap, 50, "keyscans", x >= 1, "... and this many keyscans back")               \
  X(opt, double, min_interval_s, 5.0, "s", x >= 0, "at most one verification per this much data, none within it after a loop") \
  X(opt, int, submap_half_width, 10, "keyscans", x >= 0, "the submap: the keyscans within this many of the candidate") \
  X(opt, double, keyscan_voxel, 0.4, "m", x > 0, "keyscans are kept downsampled to this voxel")       \
  X(opt, int, icp_iterations, 30, "", x >= 1, "point-to-plane ICP against the submap")                \
  X(opt, double, icp_max_residual, 0.5, "m", x > 0, "residuals beyond this are left out")             \
  X(opt, double, fitness_threshold, 0.1, "m", x > 0, "accepted: RMS point-to-plane distance of the inliers below this ...") \
  X(opt, double, min_inlier_ratio, 0.4, "", x >= 0 && x <= 1, "... with this fraction of the keyscan's points on the submap's planes ...") \
  X(opt, double, min_constraint, 0.02, "", x >= 0, "... whose planes constrain every direction (0-1/3; the ground alone: 0) ...") \
  X(opt, double, max_correction_m, 1.0, "m", x >= 0, "... and a correction below this ...")            \
  X(opt, double, max_correction_rad, 0.1, "rad", x >= 0, "... and this ...")                          \
  X(opt, double, max_correction_per_m, 0.05, "", x >= 0, "... plus this fraction of the path since the candidate") \
  X(opt, double, min_correction_m, 0.03, "m", x >= 0, "not applied: a correction below this and min_correction_rad (the ICP's own noise; 0: apply all)") \
  X(opt, double, min_correction_rad, 0.003, "rad", x >= 0, "... and this")                              \
  X(opt, double, odometry_sigma_m, 0.01, "m/m", x > 0, "pose graph: odometry edges' sigma per metre travelled (and a floor) ...") \
  X(opt, double, odometry_sigma_rad, 0.001, "rad/m", x > 0, "... and in rotation")                    \
  X(opt, double, loop_sigma_m, 0.05, "m", x > 0, "the loop edge's sigma ...")                          \
  X(opt, double, loop_sigma_rad, 0.005, "rad", x > 0, "... in yaw ...")                                \
  X(opt, double, loop_sigma_tilt_rad, 0.1, "rad", x > 0, "... about the horizontal axes (the tilt, which the IMU knows better)") \
  X(opt, bool, async, true, "", true, "the correction runs on its own thread while the odometry goes on (false: in line)")

struct LoopOptions {
  CLIC_LOOP_OPTIONS(CLIC_OPTION_MEMBER)
  CLIC_OPTION_VISITOR(CLIC_LOOP_OPTIONS)
  /// The ICP's plane fit: map.knn, map.max_neighbor_distance, map.plane_threshold.
  int knn = 5;
  double max_neighbor_distance = 1.0;
  double plane_threshold = 0.1;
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
  bool within_noise = false;   ///< refused only as its correction is within the ICP's noise
};

/// Aligns keyscans[current] to the submap around keyscans[match] (their estimated poses) starting
/// from the current keyscan's estimated pose, and decides.
IcpResult VerifyLoop(const std::vector<Keyscan>& keyscans, int current, int match, const LoopOptions& o);

}  // namespace clic::loop
