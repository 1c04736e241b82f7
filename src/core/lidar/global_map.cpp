#include "clic/lidar/global_map.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <sstream>

namespace clic::lidar {

GlobalMap::GlobalMap(double voxel, size_t max_points, bool keep_keyscans)
    : inv_voxel_(1.0 / voxel), max_points_(max_points), keep_(keep_keyscans) {}

int64_t GlobalMap::VoxelKey(const Eigen::Vector3d& p) const {
  constexpr int64_t kBias = int64_t{1} << 20;
  const int64_t x = static_cast<int64_t>(std::floor(p.x() * inv_voxel_)) + kBias;
  const int64_t y = static_cast<int64_t>(std::floor(p.y() * inv_voxel_)) + kBias;
  const int64_t z = static_cast<int64_t>(std::floor(p.z() * inv_voxel_)) + kBias;
  return (x << 42) | (y << 21) | z;
}

bool GlobalMap::Add(const std::vector<Eigen::Vector3d>& points_w) {
  for (const Eigen::Vector3d& p : points_w) {
    if (points_.size() >= max_points_) {
      full_ = true;
      return false;
    }
    if (index_.emplace(VoxelKey(p), static_cast<uint32_t>(points_.size())).second) points_.push_back(p.cast<float>());
  }
  return true;
}

bool GlobalMap::AddKeyscan(int64_t t_ns, const Eigen::Isometry3d& T_w_i, const std::vector<Eigen::Vector3d>& points_w) {
  if (keep_ && !full_) {
    Kept k{t_ns, T_w_i, {}};
    const Eigen::Isometry3d T_i_w = T_w_i.inverse();
    std::unordered_map<int64_t, bool> seen;
    for (const Eigen::Vector3d& p_w : points_w) {
      const Eigen::Vector3d p_i = T_i_w * p_w;
      if (seen.emplace(VoxelKey(p_i), true).second) k.points_i.push_back(p_i.cast<float>());
    }
    keyscans_.push_back(std::move(k));
  }
  return Add(points_w);
}

size_t GlobalMap::Correct(const std::vector<std::pair<int64_t, Eigen::Isometry3d>>& poses) {
  size_t moved = 0;
  for (Kept& k : keyscans_) {
    const auto it = std::lower_bound(poses.begin(), poses.end(), k.t_ns,
                                     [](const auto& pose, int64_t t) { return pose.first < t; });
    if (it == poses.end() || it->first != k.t_ns) continue;
    k.T_w_i = it->second;
    ++moved;
  }
  index_.clear();
  points_.clear();
  full_ = false;
  std::vector<Eigen::Vector3d> points_w;
  for (const Kept& k : keyscans_) {
    points_w.clear();
    for (const Eigen::Vector3f& p : k.points_i) points_w.push_back(k.T_w_i * p.cast<double>());
    if (!Add(points_w)) break;
  }
  return moved;
}

bool WritePcd(const std::string& path, const std::vector<Eigen::Vector3f>& points) {
  std::ofstream out(path, std::ios::binary);
  if (!out) return false;
  out << "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n"
      << "WIDTH " << points.size() << "\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS " << points.size() << "\nDATA binary\n";
  for (const Eigen::Vector3f& p : points) out.write(reinterpret_cast<const char*>(p.data()), 3 * sizeof(float));
  return static_cast<bool>(out);
}

bool ReadPcd(const std::string& path, std::vector<Eigen::Vector3f>* points) {
  std::ifstream in(path, std::ios::binary);
  std::string line;
  size_t n = 0;
  bool fields_ok = false, binary = false;
  while (std::getline(in, line)) {
    if (line.rfind("FIELDS", 0) == 0) fields_ok = line == "FIELDS x y z";
    if (line.rfind("POINTS", 0) == 0) n = std::stoul(line.substr(7));
    if (line.rfind("DATA", 0) == 0) {
      binary = line == "DATA binary";
      break;
    }
  }
  if (!in || !fields_ok || !binary) return false;
  points->resize(n);
  in.read(reinterpret_cast<char*>(points->data()), static_cast<std::streamsize>(n * 3 * sizeof(float)));
  return static_cast<size_t>(in.gcount()) == n * 3 * sizeof(float);
}

}  // namespace clic::lidar
