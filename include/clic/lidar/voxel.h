#pragma once
/// Voxel grids over points: one key per voxel, and a keyscan's points in its own frame with one
/// point per voxel (the global map's and the loop detector's keyscans).
#include <Eigen/Geometry>

#include <cmath>
#include <cstdint>
#include <unordered_set>
#include <vector>

namespace clic::lidar {

/// The key of the voxel (edge 1 / inv_voxel) holding p: the index per axis biased into [0, 2^21),
/// 21 bits each (+-1e6 voxels, far beyond any LiDAR range).
inline int64_t VoxelKey(const Eigen::Vector3d& p, double inv_voxel) {
  const auto cell = [inv_voxel](double x) {
    return (static_cast<int64_t>(std::floor(x * inv_voxel)) + (int64_t{1} << 20)) & 0x1fffff;
  };
  return (cell(p.x()) << 42) | (cell(p.y()) << 21) | cell(p.z());
}

/// World points seen from the pose T_w_i, in that frame (T_w_i^-1 p), the first of each voxel.
inline std::vector<Eigen::Vector3f> PointsInFrame(const std::vector<Eigen::Vector3d>& points_w,
                                                  const Eigen::Isometry3d& T_w_i, double voxel) {
  const Eigen::Isometry3d T_i_w = T_w_i.inverse();
  const double inv = 1.0 / voxel;
  std::unordered_set<int64_t> taken;
  std::vector<Eigen::Vector3f> out;
  for (const Eigen::Vector3d& p_w : points_w) {
    const Eigen::Vector3d p = T_i_w * p_w;
    if (taken.insert(VoxelKey(p, inv)).second) out.push_back(p.cast<float>());
  }
  return out;
}

}  // namespace clic::lidar
