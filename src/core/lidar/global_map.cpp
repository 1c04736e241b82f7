#include "clic/lidar/global_map.h"

#include "clic/lidar/voxel.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>

namespace clic::lidar {

GlobalMap::GlobalMap(double voxel, size_t max_points, bool keep_keyscans)
    : inv_voxel_(1.0 / voxel), max_points_(max_points), keep_(keep_keyscans) {}

bool GlobalMap::Add(const std::vector<Eigen::Vector3d>& points_w) {
  for (const Eigen::Vector3d& p : points_w) {
    if (Size() >= max_points_) {
      full_ = true;
      return false;
    }
    if (index_.emplace(VoxelKey(p, inv_voxel_), static_cast<uint32_t>(points_.size())).second) {
      points_.push_back(p.cast<float>());
    }
  }
  return true;
}

bool GlobalMap::AddKeyscan(int64_t t_ns, const Eigen::Isometry3d& T_w_i, const std::vector<Eigen::Vector3d>& points_w) {
  if (keep_ && !full_) keyscans_.push_back({t_ns, T_w_i, PointsInFrame(points_w, T_w_i, 1.0 / inv_voxel_)});
  const bool added = Add(points_w);
  if (spill_ && ++keyscans_since_spill_ >= 50) {
    keyscans_since_spill_ = 0;
    Spill(T_w_i.translation());
  }
  return added;
}

GlobalMap::SpillFile::~SpillFile() {
  out.close();
  std::remove(path.c_str());
}

void GlobalMap::SpillTo(const std::string& path, double radius) {
  if (keep_) return;
  spill_ = std::make_unique<SpillFile>();
  spill_->path = path;
  spill_->out.open(path, std::ios::binary | std::ios::trunc);
  if (!spill_->out) spill_.reset();  // unwritable: everything stays in memory
  spill_radius_ = radius;
}

void GlobalMap::Spill(const Eigen::Vector3d& center) {
  const float r_sq = static_cast<float>(spill_radius_ * spill_radius_);
  const Eigen::Vector3f c = center.cast<float>();
  std::vector<Eigen::Vector3f> kept;
  for (const Eigen::Vector3f& p : points_) {
    if ((p - c).squaredNorm() > r_sq) {
      spill_->out.write(reinterpret_cast<const char*>(p.data()), 3 * sizeof(float));
      ++spilled_;
    } else {
      kept.push_back(p);
    }
  }
  if (kept.size() == points_.size()) return;
  points_ = std::move(kept);
  std::unordered_map<int64_t, uint32_t>().swap(index_);
  for (size_t i = 0; i < points_.size(); ++i) index_.emplace(VoxelKey(points_[i].cast<double>(), inv_voxel_), static_cast<uint32_t>(i));
}

bool GlobalMap::Save(const std::string& path) const {
  std::ofstream out(path, std::ios::binary);
  if (!out) return false;
  const size_t n = Size();
  out << "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n"
      << "WIDTH " << n << "\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS " << n << "\nDATA binary\n";
  if (spill_ && spilled_ > 0) {
    spill_->out.flush();
    std::ifstream in(spill_->path, std::ios::binary);
    out << in.rdbuf();
  }
  for (const Eigen::Vector3f& p : points_) out.write(reinterpret_cast<const char*>(p.data()), 3 * sizeof(float));
  return static_cast<bool>(out);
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
