#include "clic/estimator/scan_mapper.h"

#include <algorithm>

#include "clic/lidar/deskew.h"

namespace clic::estimator {

ScanMapper::ScanMapper(const lidar::LocalMapOptions& options, const std::vector<Eigen::Isometry3d>& T_imu_lidar)
    : o_(options), map_(std::make_unique<lidar::LocalMap>(options)), free_(options.dynamic) {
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
      std::vector<Eigen::Vector3d> origins;
      last_scan_w_ = lidar::ToWorld(scan.points, trajectory, T_i_l_[static_cast<size_t>(scan.lidar)], nullptr,
                                    free_.Enabled() ? &origins : nullptr);
      last_scan_end_ns_ = scan.end_ns;
      if (add_keyscans && map_->IsKeyscan(scan.end_ns, T_w_i, scan.lidar)) {
        std::vector<Eigen::Vector3d> kept = last_scan_w_;
        if (free_.Enabled()) {
          kept = free_.KeepOccupied(last_scan_w_);  // arrivals: in the free space of the views so far
          held_back_ += static_cast<int64_t>(last_scan_w_.size() - kept.size());
          // Departures: every view_interval the new view takes out of the local map what it sees through.
          if (free_.Add(scan.lidar, scan.end_ns, origins, last_scan_w_)) {
            const lidar::RangeView& view = free_.Newest(scan.lidar);
            removed_ += static_cast<int64_t>(map_->RemoveWhere(view.Origin(), o_.dynamic.max_range, [&](const Eigen::Vector3d& p) {
              return view.SawThrough(p, o_.dynamic);
            }));
          }
        }
        map_->AddKeyscan(scan.end_ns, T_w_i, kept, scan.lidar);
        if (on_keyscan) on_keyscan(scan.end_ns, T_w_i, kept);
        map_->Prune(T_w_i.translation());
        pending_.push_back({scan.end_ns, T_w_i, std::move(kept)});
        Release(false);
      }
    }
    waiting_.pop_front();
  }
}

void ScanMapper::Release(bool all) {
  // Each pending keyscan is judged by the views after it (what left its place since), once there
  // are enough of them or, with `all`, by what there is.
  while (!pending_.empty() && (all || !free_.Enabled() || free_.Judged(pending_.front().t_ns))) {
    NewKeyscan k = std::move(pending_.front());
    pending_.pop_front();
    k.points_w = free_.KeepOccupied(k.points_w, k.t_ns);
    if (new_keyscans_.size() < 64) new_keyscans_.push_back(std::move(k));  // bounded if nobody takes them
  }
}

void ScanMapper::FlushKeyscans() { Release(true); }

lidar::LocalMap& ScanMapper::ResetMap() {
  map_ = std::make_unique<lidar::LocalMap>(o_);
  free_.Clear();  // its views are where the trajectory was before the rebuild
  return *map_;
}

std::vector<NewKeyscan> ScanMapper::TakeNewKeyscans() {
  std::vector<NewKeyscan> out;
  out.swap(new_keyscans_);
  return out;
}

}  // namespace clic::estimator
