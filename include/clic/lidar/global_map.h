#pragma once
/// The global map saved at the end of a run (and on request): every keyscan's world points in a
/// voxel grid (one point per voxel) with a size cap, written as a binary PCD file.
#include <Eigen/Core>
#include <string>
#include <unordered_map>
#include <vector>

namespace clic::lidar {

class GlobalMap {
 public:
  /// voxel: grid edge (m); max_points: the map stops growing there (the cap is reported once).
  GlobalMap(double voxel, size_t max_points);
  /// Adds world points; returns false once the cap is reached (points beyond it are dropped).
  bool Add(const std::vector<Eigen::Vector3d>& points_w);
  size_t Size() const { return points_.size(); }
  bool Full() const { return full_; }
  const std::vector<Eigen::Vector3f>& Points() const { return points_; }

 private:
  double inv_voxel_;
  size_t max_points_;
  bool full_ = false;
  std::unordered_map<int64_t, uint32_t> index_;
  std::vector<Eigen::Vector3f> points_;
};

/// Writes x y z float32 points as a binary PCD (v0.7); returns false if the file cannot be written.
bool WritePcd(const std::string& path, const std::vector<Eigen::Vector3f>& points);
/// Reads a PCD written by WritePcd (binary x y z float32); returns false on another layout.
bool ReadPcd(const std::string& path, std::vector<Eigen::Vector3f>* points);

}  // namespace clic::lidar
