#pragma once
/// Free space seen by recent keyscans, to keep moving objects out of the map and the factors.
///
/// A keyscan's view remembers, for each direction from its sensor's origin, how far its rays
/// went. A point lies in space a view saw through when the view's rays passing within a few
/// centimetres of it all returned from well beyond it: nothing was there when the view was taken
/// (one ray stopping at it means it was seen there: the points near an object's outline as the
/// view sees it stay). A point of a new scan in such space is something that arrived (a car, a person); a map
/// point in the free space of a new view is something that left. Static surfaces are not, except
/// within the margin's rounding: the margin grows with the range and, for points below the sensor,
/// with how grazing the ray's path over the ground is (how far a ray passing a few centimetres
/// off a ground point goes on before it meets the ground). Those few centimetres grow with the
/// range by elevation_error: lasers whose elevations are off by a few tenths of a degree see the
/// ground tens of centimetres apart at 20 m, and at grazing angles that is metres along the ray.
#include <Eigen/Core>
#include <cstdint>
#include <deque>
#include <limits>
#include <memory>
#include <vector>

#include "clic/common/option_table.h"

namespace clic::lidar {

#define CLIC_FREE_SPACE_OPTIONS(X)                                                                          \
  X(opt, int, views, 8, "views", x >= 0 && x <= 64, "this many keyscans' views, view_interval apart, and the newest judge each point (0: moving objects are not removed)") \
  X(opt, double, view_interval, 0.5, "s", x >= 0, "time between the kept views (a car passing slowly needs seconds to leave its place)") \
  X(opt, double, max_range, 40.0, "m", x > 0, "points farther than this from a view's origin are not judged by it") \
  X(opt, double, margin, 0.3, "m", x >= 0, "a point is in a view's free space if every ray of it passing near returned from this much beyond it ...") \
  X(opt, double, margin_per_m, 0.02, "m/m", x >= 0, "... plus this per metre of range (and, below or above the sensor, what a ray grazing the ground or a ceiling adds) ...")            \
  X(opt, double, max_offset, 0.1, "m", x > 0, "... where near is within this (plus 0.3 % of the range); with no ray near, the view does not judge it") \
  X(opt, double, elevation_error, 0.02, "m/m", x >= 0 && x <= 0.2, "below or above the sensor, a point and a ray may disagree in height by this per metre of range (the beams' elevation errors: the ground one laser saw lies above another's) before the ray's going on past it says free (0: 3 cm at any range)")

struct FreeSpaceOptions {
  CLIC_FREE_SPACE_OPTIONS(CLIC_OPTION_MEMBER)
  CLIC_OPTION_VISITOR(CLIC_FREE_SPACE_OPTIONS)
};

/// What one keyscan saw: each return with the sensor's origin when it was taken (the sensor
/// moves during a sweep), binned by its direction from the sweep's middle origin (world-aligned
/// azimuth and elevation, half a degree each).
class RangeView {
 public:
  /// origins[i]: the sensor's origin when points_w[i] was measured.
  RangeView(const std::vector<Eigen::Vector3d>& origins, const std::vector<Eigen::Vector3d>& points_w);
  /// True if p lay in space this view saw through (the class comment).
  bool SawThrough(const Eigen::Vector3d& p, const FreeSpaceOptions& o) const;
  const Eigen::Vector3d& Origin() const { return origin_; }

 private:
  struct Ray {
    Eigen::Vector3f from;  ///< its origin, relative to origin_
    Eigen::Vector3f dir;   ///< unit
    float range;
  };
  Eigen::Vector3d origin_;
  int el0_ = 0;                     ///< the lowest elevation row with a ray
  std::vector<uint32_t> row_start_;  ///< rays_[row_start_[e] .. row_start_[e + 1]) are in row el0_ + e ...
  std::vector<uint16_t> az_;         ///< ... sorted by their azimuth bin, az_[i] that of rays_[i]
  std::vector<Ray> rays_;
  std::vector<uint64_t> near_;  ///< bit (e + 1) * 720 + a: a ray in row el0_ + e within a bin of azimuth bin a
};

/// For each LiDAR, the views of its newest keyscan and of `views` earlier ones, view_interval
/// apart (each LiDAR its own: a vertical one's views say little where a horizontal one looks).
class FreeSpace {
 public:
  static constexpr int64_t kAll = std::numeric_limits<int64_t>::min();
  explicit FreeSpace(const FreeSpaceOptions& o = {}) : o_(o) {}
  bool Enabled() const { return o_.views > 0; }
  /// Adds the view of LiDAR `sensor`'s keyscan ending at t_ns (origins as for RangeView); true if
  /// it is kept as a spaced view (view_interval after that LiDAR's previous one).
  bool Add(int sensor, int64_t t_ns, const std::vector<Eigen::Vector3d>& origins, const std::vector<Eigen::Vector3d>& points_w);
  /// True if one of the views taken after after_ns saw through p; `newest` > 0 looks at that many
  /// of each LiDAR's only, the newest first (a point that just arrived is in their free space).
  bool Free(const Eigen::Vector3d& p, int64_t after_ns = kAll, int newest = 0) const;
  /// The points not in the free space of those views.
  std::vector<Eigen::Vector3d> KeepOccupied(const std::vector<Eigen::Vector3d>& points_w, int64_t after_ns = kAll,
                                            int newest = 0) const;
  /// True once the newest view is `views` x view_interval (+ 0.5 s) after t_ns: a keyscan of then
  /// has met all the later views it will.
  bool Judged(int64_t t_ns) const;
  /// LiDAR `sensor`'s newest view (Add must have been called for it).
  const RangeView& Newest(int sensor) const { return *sensors_[static_cast<size_t>(sensor)].newest; }
  const FreeSpaceOptions& Options() const { return o_; }
  void Clear() { sensors_.clear(); }

 private:
  struct Timed {
    int64_t t_ns;
    std::shared_ptr<const RangeView> view;
  };
  struct Sensor {
    std::deque<Timed> spaced;  ///< at most `views`, view_interval apart
    std::shared_ptr<const RangeView> newest;
    int64_t newest_ns = 0;
  };
  FreeSpaceOptions o_;
  std::vector<Sensor> sensors_;
  int64_t newest_ns_ = kAll;
};

}  // namespace clic::lidar
