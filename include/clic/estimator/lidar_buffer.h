#pragma once
/// The estimator's LiDAR input: per LiDAR, the end of its last accepted scan and the planar points
/// of its scans until a window takes them.
#include <cstdint>
#include <deque>
#include <utility>
#include <vector>

#include "clic/common/types.h"

namespace clic::estimator {

class LidarBuffer {
 public:
  explicit LidarBuffer(size_t num_lidars);

  size_t NumLidars() const { return points_.size(); }
  /// Per LiDAR: the end of its last accepted scan (int64 min: none yet).
  const std::vector<int64_t>& LastEnds() const { return end_ns_; }
  /// Accepts LiDAR `lidar`'s scan ending at end_ns if it is newer than that LiDAR's last one
  /// (which it then becomes); false: not newer, nothing changes.
  bool Accept(int lidar, int64_t end_ns);
  /// An accepted scan's points, time-sorted, after those already buffered for its LiDAR.
  void Add(int lidar, const std::vector<LidarPoint>& points);
  /// Removes every point before end_ns; those from begin_ns on go to `out` with their LiDAR's
  /// index, LiDAR by LiDAR.
  void Take(int64_t begin_ns, int64_t end_ns, std::vector<std::pair<int, LidarPoint>>* out);
  /// Removes every point before t_ns.
  void DropBefore(int64_t t_ns);

 private:
  std::vector<std::deque<LidarPoint>> points_;  ///< per LiDAR, time-sorted
  std::vector<int64_t> end_ns_;
};

}  // namespace clic::estimator
