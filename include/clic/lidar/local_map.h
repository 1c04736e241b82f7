#pragma once
/// The local LiDAR map: world-frame points of the keyscans in a voxel hash (iVox-like: O(1)
/// insertion, no rebuilds), pruned to a radius around the current position, and point-to-plane
/// association by a plane fit of the k nearest map points with a planarity check.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <optional>
#include <unordered_map>
#include <vector>

namespace clic::lidar {

struct LocalMapOptions {
  /// Edge of a hash voxel (m); neighbours are searched in the 2x2x2 voxels around a query's
  /// octant (exact within half a voxel).
  double voxel = 1.0;
  /// At most this many points per voxel, and no two closer than min_spacing (m).
  int max_points_per_voxel = 20;
  double min_spacing = 0.15;
  /// Voxels farther than this from the current position are dropped (m): bounds the memory.
  double radius = 80.0;
  /// A scan becomes a keyscan after this motion / rotation / time since the last keyscan
  /// (keyscan_time 0: never by time alone -- a standing sensor would stack copies of the same
  /// view, each with its own small pose error, into layered surfaces).
  double keyscan_distance = 0.3;
  double keyscan_angle_deg = 5.0;
  double keyscan_time = 0.0;
  /// Plane fit: k nearest points, all within max_neighbor_distance of the query (m; at most a
  /// voxel) and within plane_threshold of the fitted plane (m).
  int knn = 5;
  double max_neighbor_distance = 1.0;
  double plane_threshold = 0.1;
  /// ... and spread in two directions: the middle eigenvalue of their scatter at least this
  /// fraction of the largest. Neighbours on one scan line (a ring seen from one place: far
  /// objects, the ground of an open field) fit every plane through that line, most of them wrong.
  double min_plane_spread = 0.05;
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

  /// The plane through the k nearest map points of p_w, if they are close and planar.
  std::optional<Plane> FindPlane(const Eigen::Vector3d& p_w) const;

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
