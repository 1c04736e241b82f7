#pragma once
/// Planar LiDAR features (paper Sec. V-A1: "compute the curvature of each point according to its
/// neighboring points, and select points with small curvature as planar points"), LOAM-style
/// (Zhang & Singh, RSS 2014, Eq. 1 and Sec. V-A), followed by a voxel downsampling that keeps real
/// points, so every kept point keeps its own timestamp for the continuous-time deskew.
///
/// Pipeline of ExtractPlanarPoints:
///  1. keep points with min_range <= r = |p| <= max_range (finite);
///  2. group by LidarPoint::ring and order each ring by LidarPoint::column (ties: input order, so
///     clouds without columns may leave column = 0 and get their order of appearance);
///  3. split each ring into segments at column gaps > max_column_gap and at depth jumps
///     |r_a - r_b| > depth_jump * min(r_a, r_b) between ring neighbours a, b;
///  4. smoothness c_i (below) for points whose window i-n..i+n lies in one segment (rings are not
///     wrapped around: the n points at each end of a ring get none);
///  5. per ring and sector, the smoothest points with c_i < planar_threshold, at most max_per_sector,
///     each pick suppressing the n ring neighbours on each side (non-maximum suppression);
///  6. VoxelDownsample(picked, voxel); the result is sorted by t_ns.
#include <cstddef>
#include <vector>

#include "clic/common/option_table.h"
#include "clic/common/types.h"

namespace clic::lidar {

/// Notes on the options (config section features):
/// - planar_threshold: a point is planar if c_i < planar_threshold, with
///     v = sum_{j in S} (p_j - p_i),   t = (p_{i+n} - p_{i-n}) / |p_{i+n} - p_{i-n}|,
///     c_i = |v - (v.t) t| / (|S| r_i)                     (|S| = 2n, r_i = |p_i|, n = neighbors).
///   This is LOAM's smoothness |v| / (|S| r_i) without the component of v along the window's chord
///   t: on a straight ring segment with uneven spacing (a tilted plane seen in perspective) v is
///   parallel to t, so c_i = 0 at any incidence (LOAM's own value grows as sec tan of the incidence:
///   0.0033 at 70 deg on a 1024-column sensor). c_i is the angle (rad) at the sensor by which p_i
///   sits off the centroid of its neighbours, across the chord. With n = 5 and ring step alpha:
///     - 90 deg corner seen at 45 deg, noise-free: c = 0.0103, 0.0068, 0.0038, 0.0018 at 0, 1, 2, 3
///       points from it at 1800 columns (0.018, 0.012, 0.0067, 0.0031 at 1024);
///     - curve of radius R at range r: c ~ (n+1)(2n+1)/12 alpha^2 r / R = 5.5 alpha^2 r / R;
///     - range noise sigma: c ~ 1.05 sigma / r (1 sigma).
///   0.002 rejects corners up to 2 points away (3 at 1024 columns) and cylinders with r / R > 30 at
///   1800 columns (> 10 at 1024). Curvature only counts at the window's scale: thinner objects
///   leave no full window (r / R > 57 at 1800 columns), thicker ones look planar over 11 points
///   (a 0.3 m pole 5 m away at 1800 columns). Plane points with 2 cm noise pass at 26 % (3 m),
///   40 % (5 m), 70 % (10 m), 96 % (20 m): enough for the sector caps, which keep only the
///   smoothest 20 per sector anyway (in the tests' noisy room every sector fills its cap).
/// - sectors, max_per_sector: 6 x 20 per ring gives <= 1920 points for 16 beams and <= 7680 for 64
///   beams before the voxel filter (the non-maximum suppression alone allows one per n+1 points:
///   50 per sector at 1800 columns, 28 at 1024).
/// - max_column_gap: unorganized clouds number their points consecutively per ring, so only depth
///   jumps split them.
/// - depth_jump: no point within n of a discontinuity gets a smoothness: neither the near
///   object's silhouette nor the occluded edge on the far surface (LOAM's occlusion check, always
///   on). 0.1 breaks a plane only beyond ~88 deg incidence at 1800 columns.
/// - reject_unreliable (LOAM's second check): the window's chord t makes an angle >
///   max_incidence_deg with the plane normal to the beam, |t . p_i| / r_i > sin(max_incidence_deg);
///   such ranges are noisy and their footprints long.
#define CLIC_FEATURE_OPTIONS(X)                                                                           \
  X(opt, double, min_range, 1.0, "m", x >= 0, "points nearer than this are ignored")                      \
  X(opt, double, max_range, 100.0, "m", x > 0, "points farther than this are ignored")                    \
  X(opt, int, neighbors, 5, "points", x >= 1, "n: ring neighbours on each side in the smoothness window (LOAM: 5)") \
  X(opt, double, planar_threshold, 0.002, "rad", x > 0, "a point is planar if its smoothness c_i is below this (see the notes)") \
  X(opt, int, sectors, 6, "", x >= 1, "each ring is split into this many sectors of equal point count")   \
  X(opt, int, max_per_sector, 20, "points", x >= 0, "planar points kept per sector, smoothest first, each suppressing its n neighbours (0: no cap)") \
  X(opt, int, max_column_gap, 3, "columns", x >= 1, "ring neighbours farther apart are in different segments (no window spans a break)") \
  X(opt, double, depth_jump, 0.1, "", x > 0, "ring neighbours whose ranges differ by more than this fraction of the nearer are in different segments") \
  X(opt, bool, reject_unreliable, true, "", true, "reject points on surfaces nearly parallel to the beam")  \
  X(opt, double, max_incidence_deg, 75.0, "deg", x > 0 && x < 90, "... beyond this incidence")            \
  X(opt, double, voxel, 0.4, "m", x >= 0, "voxel of the final downsampling (0: none)")

struct FeatureOptions {
  CLIC_FEATURE_OPTIONS(CLIC_OPTION_MEMBER)
  CLIC_OPTION_VISITOR(CLIC_FEATURE_OPTIONS)
};

/// Counts of one ExtractPlanarPoints call: input >= in_range >= planar >= output.
struct FeatureStats {
  size_t input = 0;     ///< points of the scan
  size_t in_range = 0;  ///< finite, with min_range <= r <= max_range
  size_t planar = 0;    ///< selected as planar (after sector caps), before the voxel filter
  size_t output = 0;    ///< returned (after the voxel filter)
};

/// Planar points of one scan (see the pipeline above). Every returned point is a bit-identical copy
/// of an input point. Output sorted by t_ns (stable: ties keep the order of selection). Scans with
/// rings shorter than 2n+1 points give nothing for those rings; an empty scan gives nothing.
std::vector<LidarPoint> ExtractPlanarPoints(const LidarScan& scan, const FeatureOptions& options,
                                            FeatureStats* stats = nullptr);

/// The planar points of one scan, as the estimator takes them (a scan's features do not depend on
/// the estimate: a second run may take the same ones).
struct PlanarScan {
  int lidar = 0;
  int64_t start_ns = 0, end_ns = 0;
  std::vector<LidarPoint> points;
};
inline PlanarScan ExtractPlanarScan(const LidarScan& scan, const FeatureOptions& options) {
  return {scan.lidar, scan.start_ns, scan.end_ns, ExtractPlanarPoints(scan, options)};
}

/// Voxel grid downsampling: the points are binned into cubes of edge `voxel` (m) anchored at the
/// origin (index floor(x / voxel) per axis, within +-2^20 voxels); per voxel the input point
/// nearest to the centroid of the voxel's points is kept, bit-identical (ties: the first one).
/// Output order: voxels in the order of their first point in the input. Non-finite points are
/// dropped; voxel <= 0 returns the input unchanged. O(N) with an open-addressing hash.
std::vector<LidarPoint> VoxelDownsample(const std::vector<LidarPoint>& points, double voxel);

}  // namespace clic::lidar
