#include "clic/estimator/scan_mapper.h"

#include <algorithm>

#include "clic/lidar/deskew.h"

namespace clic::estimator {

ScanMapper::ScanMapper(const lidar::LocalMapOptions& options, const std::vector<Eigen::Isometry3d>& T_imu_lidar)
    : o_(options), map_(std::make_unique<lidar::LocalMap>(options)) {
  // The extrinsic as the factors see it (a quaternion of its rotation and its translation).
  for (const Eigen::Isometry3d& T : T_imu_lidar) {
    T_i_l_.push_back(Eigen::Translation3d(T.translation()) * Eigen::Quaterniond(T.linear()));
  }
}

void ScanMapper::Add(int lidar, int64_t end_ns, std::vector<LidarPoint> points) {
  waiting_.push_back({lidar, end_ns, std::move(points)});
}

void ScanMapper::DropBefore(int64_t t_ns) {
  while (!waiting_.empty() && waiting_.front().end_ns < t_ns) waiting_.pop_front();
}

void ScanMapper::Update(int64_t final_ns, const spline::CubicTrajectory& trajectory, int64_t t0_ns, bool add_keyscans,
                        const KeyscanCallback& on_keyscan) {
  while (!waiting_.empty() && waiting_.front().end_ns < final_ns) {
    const Waiting& scan = waiting_.front();
    const auto end_pose = trajectory.PoseAt(std::max(scan.end_ns, t0_ns));
    if (end_pose) {
      const Eigen::Isometry3d T_w_i = Eigen::Translation3d(end_pose->p_w_b) * end_pose->q_w_b;
      last_scan_w_ = lidar::ToWorld(scan.points, trajectory, T_i_l_[static_cast<size_t>(scan.lidar)]);
      last_scan_end_ns_ = scan.end_ns;
      if (add_keyscans && map_->IsKeyscan(scan.end_ns, T_w_i, scan.lidar)) {
        map_->AddKeyscan(scan.end_ns, T_w_i, last_scan_w_, scan.lidar);
        if (on_keyscan) on_keyscan(scan.end_ns, T_w_i, last_scan_w_);
        map_->Prune(T_w_i.translation());
        if (new_keyscans_.size() < 64) new_keyscans_.push_back({scan.end_ns, T_w_i, last_scan_w_});  // bounded if nobody takes them
      }
    }
    waiting_.pop_front();
  }
}

lidar::LocalMap& ScanMapper::ResetMap() {
  map_ = std::make_unique<lidar::LocalMap>(o_);
  return *map_;
}

std::vector<NewKeyscan> ScanMapper::TakeNewKeyscans() {
  std::vector<NewKeyscan> out;
  out.swap(new_keyscans_);
  return out;
}

}  // namespace clic::estimator
