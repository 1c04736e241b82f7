#pragma once
/// The local LiDAR map: world-frame points of the keyscans in a voxel hash (iVox-like: O(1)
/// insertion, no rebuilds), pruned to a radius around the current position, and point-to-plane
/// association by a plane fit of the k nearest map points with a planarity check.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <functional>
#include <optional>
#include <unordered_map>
#include <vector>

#include "clic/common/option_table.h"
#include "clic/lidar/free_space.h"

namespace clic::lidar {

/// Notes (config section map): keyscan_time 0 means never by time alone -- a standing sensor
/// would stack copies of the same view, each with its own small pose error, into layered
/// surfaces. min_plane_spread: neighbours on one scan line (a ring seen from one place: far
/// objects, the ground of an open field) fit every plane through that line, most of them wrong.
/// max_plane_thickness: neighbours from two surfaces (a floor and a wall near their edge) pass
/// plane_threshold yet fit a plane tilted out of both; in a corridor those are about all the
/// LiDAR says along its axis, and they drag the estimate back (docs/results.md, degenerate worlds).
#define CLIC_LOCAL_MAP_OPTIONS(X)                                                                         \
  X(opt, double, voxel, 1.0, "m", x > 0, "edge of a hash voxel; neighbours are searched in the 2x2x2 voxels around a query's octant") \
  X(opt, int, max_points_per_voxel, 20, "points", x >= 1, "map density: at most this many points per voxel ...") \
  X(opt, double, min_spacing, 0.15, "m", x >= 0, "... none closer than this")                            \
  X(opt, double, radius, 80.0, "m", x > 0, "voxels farther than this from the current position are dropped") \
  X(opt, double, keyscan_distance, 0.3, "m", x >= 0, "a scan becomes a keyscan after this motion ...")   \
  X(opt, double, keyscan_angle_deg, 5.0, "deg", x >= 0, "... or this rotation ...")                       \
  X(opt, double, keyscan_time, 0.0, "s", x >= 0, "... or this time since the last keyscan (0: never by time alone)") \
  X(opt, int, knn, 5, "points", x >= 3, "plane fit: the k nearest map points ...")                        \
  X(opt, double, max_neighbor_distance, 1.0, "m", x > 0, "... all within this of the query (at most a voxel) ...") \
  X(opt, double, plane_threshold, 0.1, "m", x > 0, "... and within this of the fitted plane ...")        \
  X(opt, double, min_plane_spread, 0.05, "", x >= 0 && x <= 1, "... and spread in 2-D: middle / largest eigenvalue of their scatter at least this ...") \
  X(opt, double, max_plane_thickness, 0.03, "", x > 0 && x <= 1, "... and thin: smallest / middle eigenvalue at most this (1: off) ...")  \
  X(opt, int, check_neighbors, 5, "points", x >= 0 && x <= 11, "... and the next this many nearest map points (within max_neighbor_distance) within plane_threshold of it too, outside degenerate spans") \
  X(opt, FreeSpaceOptions, dynamic, {}, "", true, "moving objects: points in space recent keyscans saw through stay out of the map and the factors")

struct LocalMapOptions {
  CLIC_LOCAL_MAP_OPTIONS(CLIC_OPTION_MEMBER)
  CLIC_OPTION_VISITOR(CLIC_LOCAL_MAP_OPTIONS)
};

/// n^T x + d = 0 with |n| = 1.
struct Plane {
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
  double d = 0.0;
};

class LocalMap {
 public:
  explicit LocalMap(const LocalMapOptions& options = {});

  /// True if a scan of LiDAR `sensor` ending at t_ns with IMU pose T_w_i should become a keyscan
  /// (each LiDAR keeps its own keyscan history, so every sensor's view enters the map).
  bool IsKeyscan(int64_t t_ns, const Eigen::Isometry3d& T_w_i, int sensor = 0) const;
  /// Inserts a keyscan's world-frame points and records its pose.
  void AddKeyscan(int64_t t_ns, const Eigen::Isometry3d& T_w_i, const std::vector<Eigen::Vector3d>& points_w,
                  int sensor = 0);
  /// Drops voxels farther than the radius from p_w.
  void Prune(const Eigen::Vector3d& p_w);
  /// Drops the points within `radius` of `center` for which `drop` is true; returns how many.
  size_t RemoveWhere(const Eigen::Vector3d& center, double radius, const std::function<bool(const Eigen::Vector3d&)>& drop);

  /// The plane through the k nearest map points of p_w, if they are close and planar (and, with
  /// check_neighbors, the next check_neighbors nearest lie on it too).
  std::optional<Plane> FindPlane(const Eigen::Vector3d& p_w, bool check_neighbors = true) const;

  size_t NumPoints() const { return num_points_; }
  size_t NumVoxels() const { return voxels_.size(); }
  size_t NumKeyscans() const { return num_keyscans_; }
  bool Empty() const { return num_points_ == 0; }
  /// Every point of the map (for visualization and saving).
  std::vector<Eigen::Vector3f> Points() const;

 private:
  using Key = int64_t;
  Key KeyOf(const Eigen::Vector3d& p) const;
  Key KeyOf(int64_t x, int64_t y, int64_t z) const;
  void Insert(const Eigen::Vector3d& p);

  LocalMapOptions o_;
  double inv_voxel_;
  std::unordered_map<Key, std::vector<Eigen::Vector3f>> voxels_;
  size_t num_points_ = 0;
  size_t num_keyscans_ = 0;
  std::unordered_map<int, std::pair<int64_t, Eigen::Isometry3d>> last_keyscan_;  ///< per sensor
};

}  // namespace clic::lidar
