#include "clic/lidar/global_map.h"

#include <cmath>
#include <cstring>
#include <fstream>
#include <sstream>

namespace clic::lidar {

GlobalMap::GlobalMap(double voxel, size_t max_points) : inv_voxel_(1.0 / voxel), max_points_(max_points) {}

bool GlobalMap::Add(const std::vector<Eigen::Vector3d>& points_w) {
  constexpr int64_t kBias = int64_t{1} << 20;
  for (const Eigen::Vector3d& p : points_w) {
    if (points_.size() >= max_points_) {
      full_ = true;
      return false;
    }
    const int64_t x = static_cast<int64_t>(std::floor(p.x() * inv_voxel_)) + kBias;
    const int64_t y = static_cast<int64_t>(std::floor(p.y() * inv_voxel_)) + kBias;
    const int64_t z = static_cast<int64_t>(std::floor(p.z() * inv_voxel_)) + kBias;
    if (index_.emplace((x << 42) | (y << 21) | z, static_cast<uint32_t>(points_.size())).second) {
      points_.push_back(p.cast<float>());
    }
  }
  return true;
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
