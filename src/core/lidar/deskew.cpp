#include "clic/lidar/deskew.h"

#include <algorithm>

namespace clic::lidar {

std::vector<Eigen::Vector3d> ToWorld(const std::vector<LidarPoint>& points, const spline::CubicTrajectory& T_w_i,
                                     const Eigen::Isometry3d& T_i_l, size_t* clamped, std::vector<Eigen::Vector3d>* origins) {
  std::vector<Eigen::Vector3d> out;
  if (origins) origins->clear();
  if (!T_w_i.Valid()) return out;
  out.reserve(points.size());
  size_t n_clamped = 0;
  for (const LidarPoint& p : points) {
    const int64_t t = std::clamp(p.t_ns, T_w_i.MinTimeNs(), T_w_i.MaxTimeNs());
    n_clamped += t != p.t_ns;
    const spline::Pose pose = *T_w_i.PoseAt(t);
    out.push_back(pose.p_w_b + pose.q_w_b * (T_i_l * p.p.cast<double>()));
    if (origins) origins->push_back(pose.p_w_b + pose.q_w_b * T_i_l.translation());
  }
  if (clamped) *clamped = n_clamped;
  return out;
}

std::vector<Eigen::Vector3d> Deskew(const std::vector<LidarPoint>& points, const spline::CubicTrajectory& T_w_i,
                                    const Eigen::Isometry3d& T_i_l, int64_t t_ref_ns, size_t* clamped) {
  const auto ref = T_w_i.PoseAt(t_ref_ns);
  if (!ref) return {};
  const Eigen::Isometry3d T_l_w = (Eigen::Translation3d(ref->p_w_b) * ref->q_w_b * T_i_l).inverse();
  std::vector<Eigen::Vector3d> out = ToWorld(points, T_w_i, T_i_l, clamped);
  for (Eigen::Vector3d& p : out) p = T_l_w * p;
  return out;
}

}  // namespace clic::lidar
