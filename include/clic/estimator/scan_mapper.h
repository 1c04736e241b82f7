#pragma once
/// The local map's input: the accepted scans wait until every point has its final pose; then
/// each is deskewed into the world (the newest kept for display) and, if it is a keyscan, enters
/// the local map -- without its points in space the recent keyscans saw through (things that
/// arrived), and taking out the map points in space it sees through (things that left). The
/// keyscans for the saved map wait for map.dynamic.views more, whose views judge them too.
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <vector>

#include <Eigen/Geometry>

#include "clic/common/types.h"
#include "clic/lidar/local_map.h"
#include "clic/spline/trajectory.h"

namespace clic::estimator {

/// A keyscan that entered the local map: its end time, the IMU pose then, its world points.
struct NewKeyscan {
  int64_t t_ns = 0;
  Eigen::Isometry3d T_w_i = Eigen::Isometry3d::Identity();
  std::vector<Eigen::Vector3d> points_w;
};

class ScanMapper {
 public:
  /// T_imu_lidar: each LiDAR's extrinsic.
  ScanMapper(const lidar::LocalMapOptions& options, const std::vector<Eigen::Isometry3d>& T_imu_lidar);

  /// An accepted scan of LiDAR `lidar` ending at end_ns, its points time-sorted.
  void Add(int lidar, int64_t end_ns, std::vector<LidarPoint> points);
  /// Drops the waiting scans that end before t_ns.
  void DropBefore(int64_t t_ns);
  /// Every waiting scan that ends before final_ns leaves: into the world frame with the
  /// trajectory (each point with the pose at its own time; before t0_ns the pose at t0_ns), and,
  /// if add_keyscans and the map takes it as a keyscan, into the local map (then on_keyscan is
  /// called with the points that entered and the map pruned around it).
  using KeyscanCallback =
      std::function<void(int64_t t_ns, const Eigen::Isometry3d& T_w_i, const std::vector<Eigen::Vector3d>& points_w)>;
  void Update(int64_t final_ns, const spline::CubicTrajectory& trajectory, int64_t t0_ns, bool add_keyscans,
              const KeyscanCallback& on_keyscan);

  const lidar::LocalMap& Map() const { return *map_; }
  /// Replaces the local map by an empty one (for a rebuild).
  lidar::LocalMap& ResetMap();
  /// The keyscans that entered the local map, once map.dynamic.views later ones have judged
  /// them, since the last call (at most 64 are kept).
  std::vector<NewKeyscan> TakeNewKeyscans();
  /// The keyscans still waiting for later views, judged by the views there are (at the end).
  void FlushKeyscans();
  /// True if p lies in space the newest view of a LiDAR saw through (a moving object's point).
  bool InFreeSpace(const Eigen::Vector3d& p_w) const { return free_.Free(p_w, lidar::FreeSpace::kAll, kNewestViews); }
  /// Points kept out of the local map as they arrived in free space / taken out of it as free
  /// space was seen where they were.
  int64_t HeldBack() const { return held_back_; }
  int64_t Removed() const { return removed_; }
  /// The newest scan that left, in the world frame, and its end time.
  const std::vector<Eigen::Vector3d>& LastScanWorld() const { return last_scan_w_; }
  int64_t LastScanEndNs() const { return last_scan_end_ns_; }

 private:
  struct Waiting {
    int lidar;
    int64_t end_ns;
    std::vector<LidarPoint> points;
  };
  lidar::LocalMapOptions o_;
  std::vector<Eigen::Isometry3d> T_i_l_;
  std::unique_ptr<lidar::LocalMap> map_;
  std::deque<Waiting> waiting_;
  /// The pending keyscans judged by enough later views (all: every one) move to new_keyscans_.
  void Release(bool all);

  /// The windows' points are judged by the newest views only: a point that just arrived is in
  /// their free space, and checking every view for every point of every window costs too much.
  static constexpr int kNewestViews = 1;
  lidar::FreeSpace free_;
  std::deque<NewKeyscan> pending_;  ///< entered the local map; waiting for later views
  std::vector<NewKeyscan> new_keyscans_;
  int64_t held_back_ = 0, removed_ = 0;
  std::vector<Eigen::Vector3d> last_scan_w_;
  int64_t last_scan_end_ns_ = 0;
};

}  // namespace clic::estimator
