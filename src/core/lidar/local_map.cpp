#include "clic/lidar/local_map.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

namespace clic::lidar {
namespace {

constexpr int64_t kBias = int64_t{1} << 20;  // voxel indices in [-2^20, 2^20) per axis
constexpr int kMaxKnn = 16;

}  // namespace

LocalMap::LocalMap(const LocalMapOptions& options) : o_(options), inv_voxel_(1.0 / options.voxel) {}

LocalMap::Key LocalMap::KeyOf(int64_t x, int64_t y, int64_t z) const {
  return ((x + kBias) << 42) | ((y + kBias) << 21) | (z + kBias);
}

LocalMap::Key LocalMap::KeyOf(const Eigen::Vector3d& p) const {
  return KeyOf(static_cast<int64_t>(std::floor(p.x() * inv_voxel_)), static_cast<int64_t>(std::floor(p.y() * inv_voxel_)),
               static_cast<int64_t>(std::floor(p.z() * inv_voxel_)));
}

bool LocalMap::IsKeyscan(int64_t t_ns, const Eigen::Isometry3d& T_w_i, int sensor) const {
  const auto it = last_keyscan_.find(sensor);
  if (it == last_keyscan_.end()) return true;
  const auto& [t_last, T_last] = it->second;
  const Eigen::Isometry3d delta = T_last.inverse() * T_w_i;
  const double angle = Eigen::AngleAxisd(delta.linear()).angle();
  return delta.translation().norm() > o_.keyscan_distance || angle > o_.keyscan_angle_deg * M_PI / 180.0 ||
         (o_.keyscan_time > 0.0 && static_cast<double>(t_ns - t_last) * 1e-9 > o_.keyscan_time);
}

void LocalMap::Insert(const Eigen::Vector3d& p) {
  auto& voxel = voxels_[KeyOf(p)];
  if (static_cast<int>(voxel.size()) >= o_.max_points_per_voxel) return;
  const Eigen::Vector3f q = p.cast<float>();
  const float min_sq = static_cast<float>(o_.min_spacing * o_.min_spacing);
  for (const Eigen::Vector3f& other : voxel) {
    if ((other - q).squaredNorm() < min_sq) return;
  }
  voxel.push_back(q);
  ++num_points_;
}

void LocalMap::AddKeyscan(int64_t t_ns, const Eigen::Isometry3d& T_w_i, const std::vector<Eigen::Vector3d>& points_w,
                          int sensor) {
  for (const Eigen::Vector3d& p : points_w) Insert(p);
  last_keyscan_[sensor] = std::make_pair(t_ns, T_w_i);
  ++num_keyscans_;
}

void LocalMap::Prune(const Eigen::Vector3d& p_w) {
  const double r_sq = o_.radius * o_.radius;
  for (auto it = voxels_.begin(); it != voxels_.end();) {
    const bool far = it->second.empty() || (it->second.front().cast<double>() - p_w).squaredNorm() > r_sq;
    if (far) {
      num_points_ -= it->second.size();
      it = voxels_.erase(it);
    } else {
      ++it;
    }
  }
}

size_t LocalMap::RemoveWhere(const Eigen::Vector3d& center, double radius,
                             const std::function<bool(const Eigen::Vector3d&)>& drop) {
  const double reach = radius + std::sqrt(3.0) * o_.voxel;  // a voxel's first point to its farthest
  size_t removed = 0;
  for (auto it = voxels_.begin(); it != voxels_.end();) {
    std::vector<Eigen::Vector3f>& pts = it->second;
    if (!pts.empty() && (pts.front().cast<double>() - center).squaredNorm() <= reach * reach) {
      const size_t before = pts.size();
      pts.erase(std::remove_if(pts.begin(), pts.end(), [&](const Eigen::Vector3f& p) { return drop(p.cast<double>()); }),
                pts.end());
      removed += before - pts.size();
    }
    if (pts.empty()) {
      it = voxels_.erase(it);
    } else {
      ++it;
    }
  }
  num_points_ -= removed;
  return removed;
}

std::optional<Plane> LocalMap::FindPlane(const Eigen::Vector3d& p_w, bool check_neighbors) const {
  const int k = std::min(o_.knn, kMaxKnn);
  const int n = std::min(k + (check_neighbors ? o_.check_neighbors : 0), kMaxKnn);  // the k fit, the rest check it
  // The n nearest points among the voxels around the query (insertion into a sorted array).
  std::pair<float, Eigen::Vector3f> best[kMaxKnn + 1];
  int found = 0;
  const Eigen::Vector3f q = p_w.cast<float>();
  // The 2 x 2 x 2 voxels around the query's octant: they hold every point within half a voxel
  // of it (and most of those up to a voxel away), 8 lookups instead of 27.
  const Eigen::Vector3d g = p_w * inv_voxel_;
  const int64_t cx = static_cast<int64_t>(std::floor(g.x())), cy = static_cast<int64_t>(std::floor(g.y())),
                cz = static_cast<int64_t>(std::floor(g.z()));
  const int64_t sx = g.x() - cx < 0.5 ? -1 : 1, sy = g.y() - cy < 0.5 ? -1 : 1, sz = g.z() - cz < 0.5 ? -1 : 1;
  for (int64_t dx : {int64_t{0}, sx}) {
    for (int64_t dy : {int64_t{0}, sy}) {
      for (int64_t dz : {int64_t{0}, sz}) {
        const auto it = voxels_.find(KeyOf(cx + dx, cy + dy, cz + dz));
        if (it == voxels_.end()) continue;
        for (const Eigen::Vector3f& p : it->second) {
          const float d = (p - q).squaredNorm();
          if (found == n && d >= best[n - 1].first) continue;
          int i = found < n ? found++ : n - 1;
          while (i > 0 && best[i - 1].first > d) {
            best[i] = best[i - 1];
            --i;
          }
          best[i] = {d, p};
        }
      }
    }
  }
  const double max_sq = o_.max_neighbor_distance * o_.max_neighbor_distance;
  if (found < k || best[k - 1].first > max_sq) return std::nullopt;
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (int i = 0; i < k; ++i) c += best[i].second.cast<double>();
  c /= k;
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (int i = 0; i < k; ++i) {
    const Eigen::Vector3d e = best[i].second.cast<double>() - c;
    cov += e * e.transpose();
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es;
  es.computeDirect(cov);
  if (!(es.eigenvalues()(1) >= o_.min_plane_spread * es.eigenvalues()(2))) return std::nullopt;  // a line
  if (!(es.eigenvalues()(0) <= o_.max_plane_thickness * es.eigenvalues()(1))) return std::nullopt;  // two surfaces
  Plane plane;
  plane.normal = es.eigenvectors().col(0).normalized();  // smallest eigenvalue
  plane.d = -plane.normal.dot(c);
  for (int i = 0; i < k; ++i) {
    if (std::abs(plane.normal.dot(best[i].second.cast<double>()) + plane.d) > o_.plane_threshold) return std::nullopt;
  }
  // The next nearest points lie on it too: a chance fit among scattered points (leaves) does not
  // extend beyond its five.
  for (int i = k; i < found && best[i].first <= max_sq; ++i) {
    if (std::abs(plane.normal.dot(best[i].second.cast<double>()) + plane.d) > o_.plane_threshold) return std::nullopt;
  }
  return plane;
}

std::vector<Eigen::Vector3f> LocalMap::Points() const {
  std::vector<Eigen::Vector3f> out;
  out.reserve(num_points_);
  for (const auto& [key, voxel] : voxels_) out.insert(out.end(), voxel.begin(), voxel.end());
  return out;
}

}  // namespace clic::lidar
