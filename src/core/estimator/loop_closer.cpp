#include "clic/estimator/loop_closer.h"

#include "clic/common/time.h"
#include "clic/lidar/voxel.h"

namespace clic::estimator {

void LoopCloser::AddKeyscan(int64_t t_ns, const Eigen::Isometry3d& T_w_i, const std::vector<Eigen::Vector3d>& points_w) {
  if (!keyscans_.empty()) path_m_ += (T_w_i.translation() - keyscans_.back().T_w_i.translation()).norm();
  loop::Keyscan k;
  k.t_ns = t_ns;
  k.T_w_i = T_w_i;
  k.points_i = std::make_shared<const std::vector<Eigen::Vector3f>>(lidar::PointsInFrame(points_w, T_w_i, o_.keyscan_voxel));
  k.path_m = path_m_;
  keyscans_.push_back(std::move(k));
}

std::vector<std::pair<int64_t, Eigen::Isometry3d>> LoopCloser::KeyscanPoses() const {
  std::vector<std::pair<int64_t, Eigen::Isometry3d>> out;
  out.reserve(keyscans_.size());
  for (const loop::Keyscan& k : keyscans_) out.emplace_back(k.t_ns, k.T_w_i);
  return out;
}

bool LoopCloser::Start(int64_t now_ns, const spline::CubicTrajectory& trajectory, int64_t windows) {
  if (job_ || keyscans_.empty() || (tried_ns_ && now_ns - *tried_ns_ < SecToNs(o_.min_interval_s))) return false;
  const int current = static_cast<int>(keyscans_.size()) - 1;
  const auto match = loop::FindCandidate(keyscans_, current, o_);
  if (!match) return false;
  tried_ns_ = now_ns;
  job_.emplace();
  job_->wall_start = std::chrono::steady_clock::now();
  job_->windows_at_start = windows;
  // Copies: the odometry goes on changing both while the correction is computed.
  auto work = [keyscans = keyscans_, traj = trajectory, current, m = *match, o = o_]() {
    return loop::CloseLoop(keyscans, current, m, traj, o);
  };
  job_->result = std::async(o_.async ? std::launch::async : std::launch::deferred, std::move(work));
  return true;
}

std::optional<LoopCloser::Finished> LoopCloser::Poll() {
  if (!job_) return std::nullopt;
  // (a deferred job -- loop.async false -- runs here, in line)
  if (job_->result.wait_for(std::chrono::seconds(0)) == std::future_status::timeout) return std::nullopt;
  Finished f{job_->result.get(), job_->wall_start, job_->windows_at_start};
  job_.reset();
  return f;
}

void LoopCloser::Correct(const loop::LoopCorrection& c) {
  for (size_t i = 0; i < c.keyscan_poses.size(); ++i) keyscans_[c.graph_first + i].T_w_i = c.keyscan_poses[i];
  for (size_t k = static_cast<size_t>(c.current) + 1; k < keyscans_.size(); ++k) keyscans_[k].T_w_i = c.delta * keyscans_[k].T_w_i;
}

}  // namespace clic::estimator
