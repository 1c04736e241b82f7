#include "clic/loop/loop_detector.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>

#include "clic/lidar/local_map.h"
#include "clic/common/time.h"
#include "clic/lie/so3.h"

namespace clic::loop {

std::vector<Eigen::Vector3d> WorldPoints(const Keyscan& keyscan) {
  std::vector<Eigen::Vector3d> world;
  world.reserve(keyscan.points_i->size());
  for (const Eigen::Vector3f& p : *keyscan.points_i) world.push_back(keyscan.T_w_i * p.cast<double>());
  return world;
}

std::optional<int> FindCandidate(const std::vector<Keyscan>& keyscans, int current, const LoopOptions& o) {
  if (current < 0 || current >= static_cast<int>(keyscans.size())) return std::nullopt;
  const Keyscan& cur = keyscans[static_cast<size_t>(current)];
  std::optional<int> best;
  double best_d = o.search_radius;
  for (int k = 0; k + o.min_index_gap <= current; ++k) {
    const Keyscan& ks = keyscans[static_cast<size_t>(k)];
    if (NsToSec(cur.t_ns - ks.t_ns) < o.min_time_gap_s) continue;
    const double d = (ks.T_w_i.translation() - cur.T_w_i.translation()).norm();
    if (d <= best_d) {
      best_d = d;
      best = k;
    }
  }
  return best;
}

namespace {

/// The keyscans around the candidate, none of those just before the current one, as one map.
lidar::LocalMap Submap(const std::vector<Keyscan>& keyscans, int current, int match, const LoopOptions& o) {
  lidar::LocalMapOptions mo;
  mo.radius = 1e9;  // never pruned
  mo.knn = o.knn;
  mo.max_neighbor_distance = o.max_neighbor_distance;
  mo.plane_threshold = o.plane_threshold;
  lidar::LocalMap submap(mo);
  const int lo = std::max(0, match - o.submap_half_width);
  const int hi = std::min(current - o.min_index_gap, match + o.submap_half_width);
  for (int k = lo; k <= hi; ++k) {
    const Keyscan& ks = keyscans[static_cast<size_t>(k)];
    submap.AddKeyscan(ks.t_ns, ks.T_w_i, WorldPoints(ks));
  }
  return submap;
}

/// The sums of one point-to-plane pass over the points (at R, t).
struct IcpPass {
  Eigen::Matrix<double, 6, 6> H = Eigen::Matrix<double, 6, 6>::Zero();
  Eigen::Matrix<double, 6, 1> b = Eigen::Matrix<double, 6, 1>::Zero();
  int inliers = 0;
  double sq = 0.0;     ///< squared residuals
  Eigen::Matrix3d nn = Eigen::Matrix3d::Zero(), rr = Eigen::Matrix3d::Zero();  ///< normals' and rotation Jacobians' spread
  double p_sq = 0.0;   ///< squared point ranges
};

IcpPass PointToPlanePass(const std::vector<Eigen::Vector3f>& pts, const lidar::LocalMap& submap,
                         const Eigen::Matrix3d& R, const Eigen::Vector3d& t, const LoopOptions& o) {
  // Point-to-plane Gauss-Newton, right perturbation of R and additive t:
  //   r = n^T (R p + t) + d,  dr/d theta = (p x R^T n)^T,  dr/dt = n^T.
  IcpPass s;
  for (const Eigen::Vector3f& pf : pts) {
    const Eigen::Vector3d p = pf.cast<double>();
    const Eigen::Vector3d q = R * p + t;
    const auto plane = submap.FindPlane(q);
    if (!plane) continue;
    const double res = plane->normal.dot(q) + plane->d;
    if (std::abs(res) > o.icp_max_residual) continue;
    Eigen::Matrix<double, 6, 1> J;
    J.head<3>() = p.cross(R.transpose() * plane->normal);
    J.tail<3>() = plane->normal;
    s.H += J * J.transpose();
    s.b += J * res;
    s.sq += res * res;
    ++s.inliers;
    s.nn += plane->normal * plane->normal.transpose();
    s.rr += J.head<3>() * J.head<3>().transpose();
    s.p_sq += p.squaredNorm();
  }
  return s;
}

constexpr const char* kWithinNoise = "nothing to correct: the correction is within the ICP's noise";

/// Why the verified loop is refused (nullptr: accepted).
const char* RefusedBecause(const IcpResult& r, double travelled, const LoopOptions& o) {
  if (r.inlier_ratio < o.min_inlier_ratio) return "too few points on the submap's planes";
  if (r.constraint < o.min_constraint) return "the matched planes leave a direction unconstrained";
  if (!(r.rms < o.fitness_threshold)) return "fitness above the threshold";
  if (r.correction_m > o.max_correction_m + o.max_correction_per_m * travelled || r.correction_rad > o.max_correction_rad) {
    return "a correction larger than the drift can explain";
  }
  if (r.correction_m < o.min_correction_m && r.correction_rad < o.min_correction_rad) {
    return kWithinNoise;
  }
  return nullptr;
}

}  // namespace

IcpResult VerifyLoop(const std::vector<Keyscan>& keyscans, int current, int match, const LoopOptions& o) {
  IcpResult r;
  const Keyscan& cur = keyscans[static_cast<size_t>(current)];
  const lidar::LocalMap submap = Submap(keyscans, current, match, o);
  const std::vector<Eigen::Vector3f>& pts = *cur.points_i;
  if (pts.empty() || submap.Empty()) {
    r.reason = "empty keyscan or submap";
    return r;
  }
  Eigen::Matrix3d R = cur.T_w_i.linear();
  Eigen::Vector3d t = cur.T_w_i.translation();
  IcpPass pass;
  for (r.iterations = 0; r.iterations < o.icp_iterations; ++r.iterations) {
    pass = PointToPlanePass(pts, submap, R, t, o);
    if (pass.inliers < 6) break;
    const Eigen::Matrix<double, 6, 1> dx = -(pass.H + 1e-6 * Eigen::Matrix<double, 6, 6>::Identity()).ldlt().solve(pass.b);
    R = R * so3::Exp(Eigen::Vector3d(dx.head<3>())).toRotationMatrix();
    t += dx.tail<3>();
    if (dx.head<3>().norm() < 1e-5 && dx.tail<3>().norm() < 1e-4) break;
  }
  const int inliers = pass.inliers;
  r.T_w_i.linear() = R;
  r.T_w_i.translation() = t;
  r.inlier_ratio = static_cast<double>(inliers) / static_cast<double>(pts.size());
  r.rms = inliers > 0 ? std::sqrt(pass.sq / inliers) : 0.0;
  if (inliers > 0) {
    const double c_t = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(pass.nn / inliers).eigenvalues().minCoeff();
    const double c_r = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(pass.rr / pass.p_sq).eigenvalues().minCoeff();
    r.constraint = std::min(c_t, c_r);
  }
  r.correction_m = (t - cur.T_w_i.translation()).norm();
  r.correction_rad = Eigen::AngleAxisd(cur.T_w_i.linear().transpose() * R).angle();
  const char* refused = RefusedBecause(r, cur.path_m - keyscans[static_cast<size_t>(match)].path_m, o);
  if (refused) r.reason = refused;
  r.within_noise = refused == kWithinNoise;
  r.accepted = refused == nullptr;
  return r;
}

}  // namespace clic::loop
